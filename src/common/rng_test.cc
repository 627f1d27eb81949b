#include "common/rng.h"

#include <cstdint>

#include <gtest/gtest.h>

namespace pf {
namespace {

TEST(Rng, PinnedSequence) {
  // xoshiro256** seeded through SplitMix64: every path, noise and
  // initialisation derives from these numbers, so they are pinned literally
  // (the first outputs from seed 0 are the published reference values).
  Rng r(0);
  EXPECT_EQ(r.Next(), 0x99ec5f36cb75f2b4ULL);
  EXPECT_EQ(r.Next(), 0xbf6e1f784956452aULL);
  EXPECT_EQ(r.Next(), 0x1a5f849d4933e6e0ULL);
  EXPECT_EQ(r.Next(), 0x6aa594f1262d2d2cULL);
  Rng u(42);
  EXPECT_EQ(u.Uniform01(), 0x1.5780b2e0c2ec0p-4);
  EXPECT_EQ(u.Uniform01(), 0x1.84136619b444ep-2);
  const std::uint64_t below[] = {4, 6, 6, 5, 5, 5, 5, 4};
  for (std::uint64_t expected : below) EXPECT_EQ(u.Below(7), expected);
}

TEST(Rng, StateRoundTripsAndRanges) {
  Rng a(5);
  a.Next();
  Rng b;
  b.set_state(a.state());
  for (int i = 0; i < 10; ++i) ASSERT_EQ(a.Next(), b.Next());
  Rng u(42);
  for (int i = 0; i < 1000; ++i) {
    const double x = u.Uniform01();
    ASSERT_GE(x, 0.0);
    ASSERT_LT(x, 1.0);
    ASSERT_LT(u.Below(7), 7u);
    const double y = u.Uniform(-2.0, 3.0);
    ASSERT_GE(y, -2.0);
    ASSERT_LT(y, 3.0);
  }
}

TEST(Rng, NormalHasUnitMoments) {
  Rng r(7);
  double sum = 0, sq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double z = r.Normal();
    sum += z;
    sq += z * z;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sq / n, 1.0, 0.02);
}

}  // namespace
}  // namespace pf
