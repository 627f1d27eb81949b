#include "study/obs_rollouts.h"

#include <string>
#include <vector>

#include "common/error.h"
#include "eval/evaluate.h"

namespace pf {

ObsStats ObsStatsFromRollouts(const Config& cfg, Controller& driver, int episodes, std::uint64_t first_seed) {
  if (episodes < 1 || episodes > 100000)
    throw Error("obs-stats: episodes " + std::to_string(episodes) + " must be in [1, 100000]");
  if (first_seed >= kTestSeedBase || kTestSeedBase - first_seed < static_cast<std::uint64_t>(episodes))
    throw Error("obs-stats: seeds " + std::to_string(first_seed) + " + " + std::to_string(episodes) +
                " must stay below the test seeds (" + std::to_string(kTestSeedBase) + ")");
  PathFollowEnv env = MakeEnv(cfg);
  std::vector<Observation> seen;
  for (int k = 0; k < episodes; ++k) {
    env.Reset(first_seed + static_cast<std::uint64_t>(k));
    driver.Reset(env.control_input());
    while (!env.done()) {
      const Action a = driver.Act(env.control_input());
      // A policy that builds its own observation (agent/policy.h) is measured on it.
      const Observation* own = driver.acted_on_observation();
      seen.push_back(own ? *own : env.observation());
      env.Step(a);
    }
  }
  return ComputeObsStats(
      seen.size(), [&](std::size_t i, Observation* x) { *x = seen[i]; },
      "rollouts of " + driver.name() + ": " + std::to_string(episodes) + " training tracks (seeds " +
          std::to_string(first_seed) + " ...), " + std::to_string(seen.size()) + " observations");
}

}  // namespace pf
