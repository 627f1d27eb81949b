#include "common/progress_meter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pf {

std::string DurationText(double seconds) {
  char buf[64];
  if (!(seconds >= 0.0) || std::isinf(seconds)) return "?";
  if (seconds < 10.0) {
    std::snprintf(buf, sizeof buf, "%.1f s", seconds);
  } else if (seconds < 60.0) {
    std::snprintf(buf, sizeof buf, "%.0f s", std::floor(seconds));
  } else if (seconds < 3600.0) {
    const long s = std::lround(std::floor(seconds));
    std::snprintf(buf, sizeof buf, "%ld min %02ld s", s / 60, s % 60);
  } else {
    const long m = std::lround(std::floor(seconds / 60.0));
    std::snprintf(buf, sizeof buf, "%ld h %02ld min", m / 60, m % 60);
  }
  return buf;
}

ProgressMeter::ProgressMeter(std::size_t total) : total_(total), start_(std::chrono::steady_clock::now()) {}

void ProgressMeter::Set(std::size_t done) { done_ = std::min(total_, std::max(done_, done)); }

double ProgressMeter::ElapsedSeconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

double ProgressMeter::RemainingSeconds() const {
  if (done_ == 0) return -1.0;
  return ElapsedSeconds() / static_cast<double>(done_) * static_cast<double>(total_ - done_);
}

std::string ProgressMeter::TimeText() const {
  const std::string elapsed = DurationText(ElapsedSeconds());
  if (done_ == 0 || done_ >= total_) return elapsed;
  return elapsed + ", about " + DurationText(RemainingSeconds()) + " left";
}

}  // namespace pf
