// "k/N, ETA" progress of a long loop of equal steps (frames to convert,
// files to write) on a stream, usually stderr: on a terminal one line
// redrawn in place ("\r", cleared to its end) after every step; otherwise
// (a log file, a pipe) a plain line at every tenth of the work and at the
// end, so a log stays short. The ETA is the mean time per step so far times
// the steps left.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <functional>
#include <string>

namespace pf {

// "42 s", "3 min 05 s", "1 h 02 min" (negative or not finite: "0 s").
std::string DurationText(double seconds);

// Elapsed time and the time left of a loop of `total` units whose caller
// prints its own lines (compare, robustness, domain, falsify):
// "40 s, ETA 2 min 00 s". The estimate is the mean time per finished unit
// times the units left, shown once a unit is done.
class ProgressMeter {
 public:
  explicit ProgressMeter(std::size_t total);  // starts the clock

  // Marks `done` of the total units finished (monotone; clamped to total).
  void Set(std::size_t done);
  std::size_t done() const { return done_; }
  std::size_t total() const { return total_; }
  double ElapsedSeconds() const;
  // Seconds left; negative before the first unit is done.
  double RemainingSeconds() const;
  // "12 s, ETA 40 s" ("12 s" before the first unit is done and at the end).
  std::string TimeText() const;

 private:
  std::size_t total_;
  std::size_t done_ = 0;
  std::chrono::steady_clock::time_point start_;
};

// The same, printing the line itself, for a loop of equal steps.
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
