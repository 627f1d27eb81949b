// "k/N, ETA" progress of a long loop of equal steps (frames to convert,
// files to write) on a stream, usually stderr: on a terminal one line
// redrawn in place ("\r", cleared to its end) after every step; otherwise
// (a log file, a pipe) a plain line at every tenth of the work and at the
// end, so a log stays short. The ETA is the mean time per step so far times
// the steps left.
#pragma once

#include <chrono>
#include <cstdio>
#include <functional>
#include <string>

namespace pf {

class ProgressEta {
 public:
  // Seconds since some fixed point; the steady clock unless a test gives one.
  using Clock = std::function<double()>;

  // `what` starts every line ("render: frame"); `total` steps (>= 1).
  // `out` nullptr: silent. `terminal`: redraw one line (default: whether
  // `out` is a terminal).
  ProgressEta(std::string what, int total, std::FILE* out = stderr);
  ProgressEta(std::string what, int total, std::FILE* out, bool terminal, Clock clock);

  // `done` steps (1..total) are finished.
  void Step(int done);
  // Ends the redrawn line (a newline on a terminal); idempotent.
  void Finish();
  ~ProgressEta();

  // The text of a line: "render: frame 12/300, 3.1 s, ETA 74 s".
  static std::string Line(const std::string& what, int done, int total, double elapsed_s);

 private:
  std::string what_;
  int total_;
  std::FILE* out_;
  bool terminal_;
  Clock clock_;
  double start_;
  int last_tenth_ = 0;
  bool open_line_ = false;
};

}  // namespace pf
