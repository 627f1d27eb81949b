// Controller compute time per control step (the real-time bound of the MPC
// is a median solve <= 10 ms per 0.1 s step). Each benchmark drives whole
// episodes on training paths (seeds 0..15, generated before timing) and
// times only Controller::Act (manual time); env steps and resets are not
// timed. Counters: median_ms and max_ms of Act over all timed steps.
#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "latency_counters.h"

#include "control/mpc.h"
#include "control/pure_pursuit.h"
#include "control/stanley.h"
#include "env/env.h"

namespace {

std::vector<pf::Path> TrainingPaths() {
  std::vector<pf::Path> paths;
  for (std::uint64_t seed = 0; seed < 16; ++seed)
    paths.push_back(pf::GeneratePath(seed, pf::PathGenParams{}, pf::VehicleParams{}));
  return paths;
}

void DriveTimed(benchmark::State& state, pf::Controller& c, bool first_step_only) {
  using Clock = std::chrono::steady_clock;
  static const std::vector<pf::Path> paths = TrainingPaths();
  pf::PathFollowEnv env(pf::VehicleParams{}, pf::EnvParams{}, pf::PathGenParams{});
  std::size_t path = 0;
  env.Reset(paths[path]);
  c.Reset(env.control_input());
  std::vector<double> times;
  for (auto _ : state) {
    if (env.done() || (first_step_only && env.steps() > 0)) {
      path = (path + 1) % paths.size();
      env.Reset(paths[path]);
      c.Reset(env.control_input());
    }
    const auto t0 = Clock::now();
    const pf::Action a = c.Act(env.control_input());
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    benchmark::DoNotOptimize(a);
    state.SetIterationTime(secs);
    times.push_back(secs);
    env.Step(a);
  }
  pf::bench::ReportLatencyCounters(state, times, 1e3, "ms");
}

// One MPC control step: warm-started iLQR solve (default horizon 30,
// <= 10 iterations) plus the shift; the first step of each episode is a
// cold solve (<= 50 iterations) and is included, as in an episode.
void BM_MpcStep(benchmark::State& state) {
  pf::MpcController c(pf::MpcParams{});
  DriveTimed(state, c, false);
}
BENCHMARK(BM_MpcStep)->UseManualTime()->Unit(benchmark::kMicrosecond)->MinTime(2.0);

// Only the cold first solve of an episode (no previous plan).
void BM_MpcColdSolve(benchmark::State& state) {
  pf::MpcController c(pf::MpcParams{});
  DriveTimed(state, c, true);
}
BENCHMARK(BM_MpcColdSolve)->UseManualTime()->Unit(benchmark::kMicrosecond);

// MPC step against the horizon length (steps of 0.1 s).
void BM_MpcStepHorizon(benchmark::State& state) {
  pf::MpcParams p;
  p.horizon = static_cast<int>(state.range(0));
  pf::MpcController c(p);
  DriveTimed(state, c, false);
}
BENCHMARK(BM_MpcStepHorizon)->Arg(10)->Arg(20)->Arg(30)->Arg(50)->Arg(100)->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

void BM_StanleyStep(benchmark::State& state) {
  pf::StanleyController c(pf::StanleyParams{});
  DriveTimed(state, c, false);
}
BENCHMARK(BM_StanleyStep)->UseManualTime()->Unit(benchmark::kNanosecond);

void BM_PurePursuitStep(benchmark::State& state) {
  pf::PurePursuitController c(pf::PurePursuitParams{});
  DriveTimed(state, c, false);
}
BENCHMARK(BM_PurePursuitStep)->UseManualTime()->Unit(benchmark::kNanosecond);

}  // namespace
