// The per-call latencies a manual-time benchmark collected, as the counters
// median_<unit>, p99_<unit> and max_<unit> beside Google Benchmark's mean (a control step
// must meet its deadline every step, so the tail matters, not only the mean).
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <string>
#include <vector>

namespace pf::bench {

// `times` in seconds (reordered); `per_second` converts to the unit, e.g.
// 1e3 for "ms".
inline void ReportLatencyCounters(benchmark::State& state, std::vector<double>& times, double per_second,
                                  const std::string& unit) {
  if (times.empty()) return;
  const double max = *std::max_element(times.begin(), times.end());
  const std::size_t p99 = std::min(times.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(times.size())));
  std::nth_element(times.begin(), times.begin() + static_cast<long>(p99), times.end());
  state.counters["p99_" + unit] = per_second * times[p99];
  std::nth_element(times.begin(), times.begin() + static_cast<long>(times.size() / 2), times.end());
  state.counters["median_" + unit] = per_second * times[times.size() / 2];
  state.counters["max_" + unit] = per_second * max;
}

}  // namespace pf::bench
