// Driving a list of named paths (a folder's, track/path_folder.h).
#include <gtest/gtest.h>

#include "common/error.h"
#include "control/stanley.h"
#include "eval/evaluate.h"
#include "support/error_of.h"

namespace pf {
namespace {

PathFollowEnv NoisyEnv(const PathGenParams& gen) {
  PathFollowEnv env(VehicleParams{}, EnvParams{}, gen);
  PerturbParams noise;
  noise.pose_noise = 0.1;
  noise.heading_noise = 0.01;
  env.SetPerturb(noise);
  return env;
}

// Named paths that are test tracks 1..3: driven as EvaluateOnSeeds drives
// those tracks (sensor noise included), each named, the average their mean.
TEST(EvaluateOnPaths, TestTracksAsNamedPathsGiveTheSeedsNumbers) {
  PathGenParams gen;
  gen.length = 60.0;
  std::vector<NamedPath> paths;
  for (int k = 0; k < 3; ++k)
    paths.push_back({"p" + std::to_string(k), "dir/p" + std::to_string(k) + ".csv",
                     GeneratePath(kTestSeedBase + k, gen, VehicleParams{})});
  StanleyController c(StanleyParams{});
  PathFollowEnv env = NoisyEnv(gen);
  const EvalResult named = EvaluateOnPaths(c, env, paths, false);
  EvalParams seeds;
  seeds.tracks = 3;
  const EvalResult by_seed = EvaluateOnSeeds(c, env, seeds, false);
  ASSERT_EQ(named.tracks.size(), 3u);
  double cte = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(named.tracks[k].name, paths[k].name);
    EXPECT_TRUE(by_seed.tracks[k].name.empty());
    EXPECT_EQ(named.tracks[k].metrics.seed, 0u);
    EXPECT_EQ(named.tracks[k].metrics.avg_cte, by_seed.tracks[k].metrics.avg_cte) << k;
    EXPECT_EQ(named.tracks[k].metrics.steps, by_seed.tracks[k].metrics.steps) << k;
    cte += named.tracks[k].metrics.avg_cte;
  }
  EXPECT_DOUBLE_EQ(named.average.avg_cte, cte / 3);
  // The noise follows the position in the list: path 1 alone is driven with
  // track 1's noise, not track 2's.
  const EvalResult first_only = EvaluateOnPaths(c, env, {paths[1]}, false);
  EXPECT_NE(first_only.tracks[0].metrics.avg_cte, named.tracks[1].metrics.avg_cte);
}

TEST(EvaluateOnPaths, NoPathsIsAnError) {
  StanleyController c(StanleyParams{});
  PathFollowEnv env = NoisyEnv(PathGenParams{});
  EXPECT_EQ(test::ErrorOf([&] { EvaluateOnPaths(c, env, {}, false); }), "no paths to evaluate on");
}

}  // namespace
}  // namespace pf
