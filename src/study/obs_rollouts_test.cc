#include "study/obs_rollouts.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "config/controller_factory.h"
#include "eval/evaluate.h"

namespace pf {
namespace {

TEST(ObsStatsFromRollouts, SummarisesEveryObservationOfTheDrives) {
  const Config cfg;
  auto stanley = MakeController("stanley", cfg);
  const ObsStats s = ObsStatsFromRollouts(cfg, *stanley, 2, 5);
  // One observation per step of the two episodes.
  PathFollowEnv env = MakeEnv(cfg);
  long steps = 0;
  for (std::uint64_t seed : {5u, 6u}) {
    env.Reset(seed);
    steps += RunEpisode(env, *stanley, false).metrics.steps;
  }
  EXPECT_EQ(s.count, steps);
  for (int i = 0; i < kObsSize; ++i) {
    EXPECT_LE(s.min[i], s.mean[i]) << ObsFeatureName(i);
    EXPECT_LE(s.mean[i], s.max[i]) << ObsFeatureName(i);
    EXPECT_GE(s.stddev[i], 0.0) << ObsFeatureName(i);
  }
  EXPECT_GT(s.max[3 * kLookaheadWaypoints], 1.0);  // the car drives: v [m/s]
  EXPECT_NE(s.source.find("2 training tracks"), std::string::npos) << s.source;
}

TEST(ObsStatsFromRollouts, StaysOnTrainingSeeds) {
  const Config cfg;
  auto stanley = MakeController("stanley", cfg);
  EXPECT_THROW(ObsStatsFromRollouts(cfg, *stanley, 1, kTestSeedBase), Error);
  EXPECT_THROW(ObsStatsFromRollouts(cfg, *stanley, 2, kTestSeedBase - 1), Error);
  EXPECT_THROW(ObsStatsFromRollouts(cfg, *stanley, 0, 0), Error);
}

}  // namespace
}  // namespace pf
