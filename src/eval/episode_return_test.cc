// The episode return of an evaluation: the sum of the environment's reward
// over each track, in step order, and the mean over the tracks; the other
// metrics are those of an evaluation without it.
#include <cstddef>

#include <gtest/gtest.h>

#include "control/stanley.h"
#include "eval/evaluate.h"

namespace pf {
namespace {

TEST(EpisodeReturn, IsTheSumOfEachStepsRewardAndTheAverageIsTheMeanOverTracks) {
  PathGenParams gen;
  gen.length = 60.0;
  PathFollowEnv env(VehicleParams{}, EnvParams{}, gen);
  StanleyController stanley(StanleyParams{});
  EvalParams e;
  e.tracks = 2;
  const EvalResult r = EvaluateOnSeeds(stanley, env, e, /*keep_log=*/true);
  ASSERT_EQ(r.tracks.size(), 2u);
  double mean = 0.0;
  for (const TrackResult& t : r.tracks) {
    ASSERT_FALSE(t.log.empty());
    double sum = 0.0;
    for (const StepRecord& s : t.log) sum += s.reward;
    EXPECT_EQ(t.metrics.episode_return, sum);  // the same additions in the same order
    EXPECT_EQ(t.metrics.avg_reward, sum / t.metrics.steps);
    EXPECT_GT(t.metrics.episode_return, 10.0) << "Stanley follows the path: a positive return";
    mean += t.metrics.episode_return;
  }
  EXPECT_EQ(r.average.episode_return, mean / 2.0);
}

}  // namespace
}  // namespace pf
