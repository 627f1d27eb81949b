// The runtime monitor's cost per control step (docs/safety.md; goal <= 20 us):
// models/default drives whole episodes on training paths (seeds 0..15) and
// only ShieldMonitor::Assess of its proposal is timed (manual time) — the
// prediction with its Stanley continuation included, the policy's own
// forward and the fallback not. Counters: median_us and max_us.
#include <algorithm>
#include <chrono>
#include <vector>

#include <benchmark/benchmark.h>

#include "config/controller_factory.h"
#include "latency_counters.h"

#include "agent/policy.h"
#include "config/config.h"
#include "control/shield.h"

namespace {

void BM_ShieldStep(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  const pf::Config cfg;
  pf::PolicyController policy(std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/policy.safetensors");
  pf::ShieldMonitor monitor = pf::MakeShieldMonitor(cfg, policy.settings().obs_stats);
  pf::PathFollowEnv env = pf::MakeEnv(cfg);
  std::uint64_t seed = 0;
  env.Reset(seed);
  policy.Reset(env.control_input());
  std::vector<double> times;
  for (auto _ : state) {
    if (env.done()) {
      seed = (seed + 1) % 16;
      env.Reset(seed);
      policy.Reset(env.control_input());
    }
    const pf::Action a = policy.Act(env.control_input());
    const auto t0 = Clock::now();
    const pf::ShieldAssessment check = monitor.Assess(env.control_input(), a, 1.0);
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    benchmark::DoNotOptimize(check);
    state.SetIterationTime(secs);
    times.push_back(secs);
    env.Step(a);
  }
  pf::bench::ReportLatencyCounters(state, times, 1e6, "us");
}
BENCHMARK(BM_ShieldStep)->UseManualTime()->Unit(benchmark::kMicrosecond);

}  // namespace
