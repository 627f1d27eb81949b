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

std::vector<pf::Path> TrainingPaths(const pf::PathGenParams& gen, const pf::VehicleParams& vp) {
  std::vector<pf::Path> paths;
  for (std::uint64_t seed = 0; seed < 16; ++seed) paths.push_back(pf::GeneratePath(seed, gen, vp));
  return paths;
}

// The car, its paths and its actuators (the defaults: the paper's world).
struct World {
  pf::VehicleParams vehicle;
  pf::PathGenParams gen;
  pf::PerturbParams perturb;
};

void DriveTimed(benchmark::State& state, pf::Controller& c, bool first_step_only, const World& w = World{}) {
  using Clock = std::chrono::steady_clock;
  const std::vector<pf::Path> paths = TrainingPaths(w.gen, w.vehicle);
  pf::PathFollowEnv env(w.vehicle, pf::EnvParams{}, w.gen, w.perturb);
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

// The same under the "autoware" actuator (0.2 s dead time, 0.27 s steering
// lag, 0.1 s acceleration lag), the MPC told it: the kinematic lag model
// (7 states) behind the dead-time predictor.
void BM_MpcStep_Lag(benchmark::State& state) {
  World w;
  w.perturb.action_delay = 0.2;
  w.perturb.steer_lag = 0.27;
  w.perturb.accel_lag = 0.1;
  pf::MpcParams p;
  p.delay_compensation = 0.2;
  p.steer_lag = 0.27;
  p.accel_lag = 0.1;
  pf::MpcController c(p);
  DriveTimed(state, c, false, w);
}
BENCHMARK(BM_MpcStep_Lag)->UseManualTime()->Unit(benchmark::kMicrosecond)->MinTime(2.0);

// The dynamic car on friction-limited paths (mu = 1, at most half the
// grip), the MPC planning on the dynamic model (9 states, Jacobians by
// forward differences of the simulator's step). Arg 1: planning from its
// Kalman filter (mpc.estimator = "kalman", 11 filter states whose
// Jacobian is 22 more steps of the model).
void BM_MpcStep_Dynamic(benchmark::State& state) {
  World w;
  w.vehicle.model = "dynamic";
  w.gen.max_lateral_accel = 0.5 * 9.81;
  pf::MpcParams p;
  p.model = "dynamic";
  if (state.range(0) == 1) p.estimator = "kalman";
  pf::MpcController c(p);
  DriveTimed(state, c, false, w);
}
BENCHMARK(BM_MpcStep_Dynamic)->Arg(0)->Arg(1)->UseManualTime()->Unit(benchmark::kMicrosecond)->MinTime(2.0);

// The "realistic" condition (0.1 s dead time, 0.1 s steering lag, 0.1 m /
// 0.01 rad sensor noise, 10 % longer wheelbase), the MPC told its dead time
// and lag: Arg 0 planning from the measured estimate, Arg 1 from its Kalman
// filter (docs/controllers.md, "The state estimator").
void BM_MpcStep_Realistic(benchmark::State& state) {
  World w;
  w.perturb.action_delay = 0.1;
  w.perturb.steer_lag = 0.1;
  w.perturb.pose_noise = 0.1;
  w.perturb.heading_noise = 0.01;
  w.perturb.wheelbase_scale = 1.1;
  pf::MpcParams p;
  p.delay_compensation = 0.1;
  p.steer_lag = 0.1;
  if (state.range(0) == 1) p.estimator = "kalman";
  pf::MpcController c(p);
  DriveTimed(state, c, false, w);
}
BENCHMARK(BM_MpcStep_Realistic)->Arg(0)->Arg(1)->UseManualTime()->Unit(benchmark::kMicrosecond)->MinTime(2.0);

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
