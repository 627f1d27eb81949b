// The statistics of a sweep summary against values computed by hand
// (definitions in report/seed_stats.h and docs/sweeps.md).
#include "report/seed_stats.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/error.h"

namespace pf {
namespace {

TEST(SeedStats, MeanAndSampleStandardDeviation) {
  EXPECT_DOUBLE_EQ(Mean({1, 2, 3, 4}), 2.5);
  // sum of squares 2.25 + 0.25 + 0.25 + 2.25 = 5, over n - 1 = 3.
  EXPECT_DOUBLE_EQ(SampleSd({1, 2, 3, 4}), std::sqrt(5.0 / 3.0));
  EXPECT_EQ(SampleSd({7}), 0.0);
  // The avg cte of the six seeds in docs/training.md: 0.062 +- 0.009.
  const std::vector<double> cte = {0.060, 0.073, 0.062, 0.073, 0.051, 0.053};
  EXPECT_NEAR(Mean(cte), 0.062, 5e-4);
  EXPECT_NEAR(SampleSd(cte), 0.009, 5e-4);
}

TEST(SeedStats, QuantileInterpolatesBetweenOrderStatistics) {
  // Sorted 1 2 3 4; h = 3 q.
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.25), 1.75);  // h = 0.75: 1 + 0.75 (2 - 1)
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.9), 3.7);    // h = 2.7: 3 + 0.7 (4 - 3)
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(Quantile({5}, 0.3), 5.0);
}

TEST(SeedStats, InterquartileMeanDropsTheOuterQuarters) {
  EXPECT_DOUBLE_EQ(InterquartileMean({1, 2, 10}), 13.0 / 3.0);      // n = 3: nothing dropped
  EXPECT_DOUBLE_EQ(InterquartileMean({100, 1, 3, 2}), 2.5);          // n = 4: drop 1 and 100
  EXPECT_DOUBLE_EQ(InterquartileMean({1, 2, 3, 4, 100}), 3.0);       // n = 5: drop one each side
  EXPECT_DOUBLE_EQ(InterquartileMean({8, 7, 6, 5, 4, 3, 2, 1}), 4.5);  // n = 8: drop two each side
  // Six seeds: drop the lowest (0.051) and one of the two highest (0.073).
  EXPECT_NEAR(InterquartileMean({0.060, 0.073, 0.062, 0.073, 0.051, 0.053}), (0.053 + 0.060 + 0.062 + 0.073) / 4,
              1e-15);
}

TEST(SeedStats, BootstrapOfIdenticalValuesIsThatValue) {
  const Interval ci = BootstrapCi({0.25, 0.25, 0.25}, Mean);
  EXPECT_EQ(ci.lo, 0.25);
  EXPECT_EQ(ci.hi, 0.25);
}

TEST(SeedStats, BootstrapMatchesTheExactResamplingDistribution) {
  // Two values 0 and 1: a resample's mean is 0, 0.5 or 1 with probabilities
  // 1/4, 1/2, 1/4, so the 2.5 % and 97.5 % quantiles are 0 and 1.
  const Interval two = BootstrapCi({0, 1}, Mean);
  EXPECT_EQ(two.lo, 0.0);
  EXPECT_EQ(two.hi, 1.0);
  // Three values 0, 3, 6: the resample mean is k = 0..6 with counts
  // 1 3 6 7 6 3 1 (of 27). P(mean <= 1) = 4/27 < 0.25 < P(mean <= 2) = 10/27,
  // so the 25 % quantile is 2 and, by symmetry, the 75 % quantile is 4.
  BootstrapParams half;
  half.level = 0.5;
  const Interval three = BootstrapCi({0, 3, 6}, Mean, half);
  EXPECT_EQ(three.lo, 2.0);
  EXPECT_EQ(three.hi, 4.0);
  // At 95 %: P(mean = 0) = 1/27 > 2.5 %, so the interval is the whole range.
  const Interval wide = BootstrapCi({0, 3, 6}, Mean);
  EXPECT_EQ(wide.lo, 0.0);
  EXPECT_EQ(wide.hi, 6.0);
}

TEST(SeedStats, BootstrapIsReproducibleAndInsideTheRange) {
  const std::vector<double> v = {0.267, 0.358, 0.380, 0.548, 0.864, 0.572};
  const Interval a = BootstrapCi(v, Mean), b = BootstrapCi(v, Mean);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  EXPECT_LT(a.lo, Mean(v));
  EXPECT_GT(a.hi, Mean(v));
  EXPECT_GE(a.lo, 0.267);
  EXPECT_LE(a.hi, 0.864);
  const SeedStats s = ComputeSeedStats(v);
  EXPECT_EQ(s.n, 6);
  EXPECT_DOUBLE_EQ(s.mean, Mean(v));
  EXPECT_DOUBLE_EQ(s.iqm, (0.358 + 0.380 + 0.548 + 0.572) / 4);
  EXPECT_EQ(s.mean_ci.lo, a.lo);
  EXPECT_LE(s.iqm_ci.lo, s.iqm);
  EXPECT_GE(s.iqm_ci.hi, s.iqm);
}

TEST(SeedStats, BadInputIsAnError) {
  EXPECT_THROW(Mean({}), Error);
  EXPECT_THROW(Quantile({}, 0.5), Error);
  EXPECT_THROW(Quantile({1}, 1.5), Error);
  EXPECT_THROW(InterquartileMean({}), Error);
  EXPECT_THROW(BootstrapCi({}, Mean), Error);
  BootstrapParams p;
  p.level = 1.0;
  EXPECT_THROW(BootstrapCi({1, 2}, Mean, p), Error);
  p.level = 0.95;
  p.resamples = 0;
  EXPECT_THROW(BootstrapCi({1, 2}, Mean, p), Error);
}

}  // namespace
}  // namespace pf
