// Elapsed time and an estimate of the time left, for the progress lines of
// the commands that take more than a few seconds (robustness, domain,
// falsify, compare): "[k/N] ... · 12 s, about 40 s left".
//
// The estimate assumes the remaining units cost what the finished ones did
// on average (elapsed / done x remaining); it is shown once a unit is done.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace pf {

// "0.4 s", "42 s", "3 min 05 s", "2 h 07 min".
std::string DurationText(double seconds);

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
  // "12 s, about 40 s left" ("12 s" when nothing is done yet or all is).
  std::string TimeText() const;

 private:
  std::size_t total_;
  std::size_t done_ = 0;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace pf
