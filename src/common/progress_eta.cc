#include "common/progress_eta.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace pf {

namespace {

// The estimate of both: the mean time per finished unit times the units left.
double SecondsLeft(double elapsed, std::size_t done, std::size_t total) {
  return elapsed / static_cast<double>(done) * static_cast<double>(total - done);
}

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

std::string DurationText(double s) {
  if (!std::isfinite(s) || s < 0) s = 0;
  const long t = std::lround(s);
  char buf[48];
  if (t < 60)
    std::snprintf(buf, sizeof buf, "%ld s", t);
  else if (t < 3600)
    std::snprintf(buf, sizeof buf, "%ld min %02ld s", t / 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld h %02ld min", t / 3600, (t % 3600) / 60);
  return buf;
}

ProgressMeter::ProgressMeter(std::size_t total) : total_(total), start_(std::chrono::steady_clock::now()) {}

void ProgressMeter::Set(std::size_t done) { done_ = std::min(total_, std::max(done_, done)); }

double ProgressMeter::ElapsedSeconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

double ProgressMeter::RemainingSeconds() const {
  if (done_ == 0) return -1.0;
  return SecondsLeft(ElapsedSeconds(), done_, total_);
}

std::string ProgressMeter::TimeText() const {
  const std::string elapsed = DurationText(ElapsedSeconds());
  if (done_ == 0 || done_ >= total_) return elapsed;
  return elapsed + ", ETA " + DurationText(RemainingSeconds());
}

ProgressEta::ProgressEta(std::string what, int total, std::FILE* out)
    : ProgressEta(std::move(what), total, out, out != nullptr && isatty(fileno(out)) == 1, SteadySeconds) {}

ProgressEta::ProgressEta(std::string what, int total, std::FILE* out, bool terminal, Clock clock)
    : what_(std::move(what)), total_(std::max(total, 1)), out_(out), terminal_(terminal), clock_(std::move(clock)),
      start_(clock_()) {}

std::string ProgressEta::Line(const std::string& what, int done, int total, double elapsed_s) {
  std::string line = what + " " + std::to_string(done) + "/" + std::to_string(total) + ", " + DurationText(elapsed_s);
  if (done > 0 && done < total)
    line += ", ETA " + DurationText(SecondsLeft(elapsed_s, static_cast<std::size_t>(done), static_cast<std::size_t>(total)));
  return line;
}

void ProgressEta::Step(int done) {
  if (!out_) return;
  done = std::clamp(done, 0, total_);
  const std::string line = Line(what_, done, total_, clock_() - start_);
  if (terminal_) {
    std::fprintf(out_, "\r%s\033[K", line.c_str());
    open_line_ = true;
    if (done == total_) Finish();
  } else {
    const int tenth = done * 10 / total_;
    if (last_tenth_ <= 10 && (tenth > last_tenth_ || done == total_)) {
      std::fprintf(out_, "%s\n", line.c_str());
      last_tenth_ = done == total_ ? 11 : tenth;
    }
  }
  std::fflush(out_);
}

void ProgressEta::Finish() {
  if (out_ && open_line_) {
    std::fputc('\n', out_);
    std::fflush(out_);
  }
  open_line_ = false;
}

ProgressEta::~ProgressEta() { Finish(); }

}  // namespace pf
