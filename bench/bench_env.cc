// ENV workload (README, "Benchmarks"): one environment step (model, projection,
// reward, observation), averaged over whole episodes driven by a fixed simple
// controller that reads only the observation. Paths are generated before
// timing; episodes start with Reset(path), which is timed with the steps.
#include <algorithm>
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "common/rng.h"
#include "env/env.h"

namespace {

// Steers toward the 4th waypoint ahead and corrects speed toward its v_ref.
pf::Action SimpleController(const pf::Observation& o) {
  const double heading_err = std::atan2(o[7], o[6]);
  const double dv = o[2 * pf::kLookaheadWaypoints + 3];
  return {std::clamp(1.5 * heading_err, -1.0, 1.0), std::clamp(-0.3 * dv, -1.0, 1.0)};
}

// Whole episodes on 16 pre-generated paths; `vp` and `perturb` pick the world.
void RunEnvSteps(benchmark::State& state, const pf::VehicleParams& vp, const pf::PathGenParams& gp,
                 const pf::PerturbParams& perturb) {
  const pf::EnvParams ep;
  std::vector<pf::Path> paths;
  for (std::uint64_t seed = 0; seed < 16; ++seed) paths.push_back(pf::GeneratePath(seed, gp, vp));
  pf::PathFollowEnv env(vp, ep, gp, perturb);
  std::size_t k = 0;
  env.Reset(paths[0]);
  std::int64_t steps = 0;
  double reward_sum = 0.0;
  for (auto _ : state) {
    if (env.done()) env.Reset(paths[++k % paths.size()]);
    const pf::StepResult r = env.Step(SimpleController(env.observation()));
    reward_sum += r.reward;
    ++steps;
  }
  benchmark::DoNotOptimize(reward_sum);
  state.SetItemsProcessed(steps);
  state.counters["episodes"] = static_cast<double>(k + 1);
}

void BM_EnvStep(benchmark::State& state) {
  RunEnvSteps(state, pf::VehicleParams{}, pf::PathGenParams{}, pf::PerturbParams{});
}
BENCHMARK(BM_EnvStep)->MinTime(1.0);

// The real world at once (docs/robustness.md): the dynamic car on
// friction-limited paths, with dead time, both lags, a steering
// misalignment, noise on every sensor and a longer, heavier car.
void BM_EnvStep_RealWorld(benchmark::State& state) {
  pf::VehicleParams vp;
  vp.model = "dynamic";
  pf::PathGenParams gp;
  gp.max_lateral_accel = 4.9;
  pf::PerturbParams p;
  p.action_delay = 0.2;
  p.steer_lag = 0.27;
  p.accel_lag = 0.1;
  p.steer_bias_deg = 0.5;
  p.pose_noise = 0.1;
  p.heading_noise = 0.01;
  p.speed_noise = 0.1;
  p.wheelbase_scale = 1.1;
  p.mass_scale = 1.2;
  p.friction = 1.0;
  RunEnvSteps(state, vp, gp, p);
}
BENCHMARK(BM_EnvStep_RealWorld)->MinTime(1.0);

void BM_PathGenerate(benchmark::State& state) {
  const pf::VehicleParams vp;
  const pf::PathGenParams gp;
  std::uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(pf::GeneratePath(seed++, gp, vp));
}
BENCHMARK(BM_PathGenerate);

// Short random-action episodes (about 20 steps, as a learner's first ones)
// on new generated paths: Reset(seed) produces the path as the episode
// needs it (docs/environment.md, "Reference paths"); the _WholePath
// baseline generates each path whole first and hands it over with
// Reset(path), which also validates it (a few per cent of its time).
void ShortEpisodes(benchmark::State& state, bool whole_path) {
  const pf::VehicleParams vp;
  const pf::PathGenParams gp;
  pf::PathFollowEnv env(vp, pf::EnvParams{}, gp);
  pf::Rng actions(1);
  std::uint64_t seed = 0;
  std::int64_t steps = 0;
  for (auto _ : state) {
    if (whole_path)
      env.Reset(pf::GeneratePath(seed, gp, vp), seed);
    else
      env.Reset(seed);
    ++seed;
    while (!env.done()) {
      env.Step({actions.Uniform(-1.0, 1.0), actions.Uniform(-1.0, 1.0)});
      ++steps;
    }
  }
  state.SetItemsProcessed(steps);
  state.counters["steps_per_episode"] = static_cast<double>(steps) / static_cast<double>(seed);
}
void BM_ShortEpisodes(benchmark::State& state) { ShortEpisodes(state, false); }
void BM_ShortEpisodes_WholePath(benchmark::State& state) { ShortEpisodes(state, true); }
BENCHMARK(BM_ShortEpisodes)->MinTime(1.0);
BENCHMARK(BM_ShortEpisodes_WholePath)->MinTime(1.0);

}  // namespace
