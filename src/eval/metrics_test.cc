// The paper's Table I metrics of one episode and their average over tracks.
#include <vector>

#include <gtest/gtest.h>

#include "eval/evaluate.h"

namespace pf {
namespace {

TEST(Metrics, OneEpisode) {
  const TrackMetrics m = ComputeMetrics({0.1, 0.5, 0.3}, {1.0, 0.0, 2.0}, 0.25, EndReason::kCteExceeded);
  EXPECT_EQ(m.steps, 3);
  EXPECT_DOUBLE_EQ(m.avg_cte, 0.3);
  EXPECT_EQ(m.max_cte, 0.5);
  EXPECT_DOUBLE_EQ(m.avg_abs_dv, 1.0);
  EXPECT_EQ(m.max_abs_dv, 2.0);
  EXPECT_EQ(m.completion_pct, 25.0);
  EXPECT_EQ(m.end_reason, EndReason::kCteExceeded);
}

TEST(Metrics, AnEpisodeWithoutStepsHasZeros) {
  const TrackMetrics m = ComputeMetrics({}, {}, 0.0, EndReason::kTimeLimit);
  EXPECT_EQ(m.steps, 0);
  EXPECT_EQ(m.avg_cte, 0.0);
  EXPECT_EQ(m.max_cte, 0.0);
  EXPECT_EQ(m.avg_abs_dv, 0.0);
  EXPECT_EQ(m.end_reason, EndReason::kTimeLimit);
}

TEST(Metrics, AverageIsTheMeanOfEachMetric) {
  std::vector<TrackResult> tracks(2);
  tracks[0].metrics = ComputeMetrics({0.2, 0.4}, {0.5, 1.5}, 1.0, EndReason::kPathCompleted);
  tracks[0].metrics.avg_reward = 1.0;
  tracks[1].metrics = ComputeMetrics({0.1, 0.1, 0.1}, {0.0, 0.0, 3.0}, 0.5, EndReason::kCteExceeded);
  tracks[1].metrics.avg_reward = -1.0;
  const TrackMetrics a = AverageMetrics(tracks);
  EXPECT_DOUBLE_EQ(a.avg_cte, (0.3 + 0.1) / 2);
  EXPECT_DOUBLE_EQ(a.max_cte, (0.4 + 0.1) / 2);
  EXPECT_DOUBLE_EQ(a.avg_abs_dv, (1.0 + 1.0) / 2);
  EXPECT_DOUBLE_EQ(a.max_abs_dv, (1.5 + 3.0) / 2);
  EXPECT_DOUBLE_EQ(a.completion_pct, 75.0);
  EXPECT_DOUBLE_EQ(a.avg_reward, 0.0);
  EXPECT_EQ(a.steps, 3);  // 2.5 rounds away from zero
  EXPECT_EQ(AverageMetrics({}).steps, 0);
}

}  // namespace
}  // namespace pf
