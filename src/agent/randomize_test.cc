#include "agent/randomize.h"

#include <gtest/gtest.h>

namespace pf {
namespace {

RandomizeParams Ranges(bool joint) {
  RandomizeParams r;
  r.probability = 0.8;
  r.joint = joint;
  r.action_delay_max = 0.2;
  r.steer_lag_max = 0.3;
  r.accel_lag_max = 0.2;
  r.steer_bias_deg_max = 1.0;
  r.pose_noise_max = 0.15;
  r.heading_noise_max = 0.015;
  r.speed_noise_max = 0.1;
  r.wheelbase_scale_min = 0.9;
  r.wheelbase_scale_max = 1.2;
  return r;
}

TEST(Randomize, OffReturnsTheBaseWorld) {
  PerturbParams base;
  base.pose_noise = 0.05;
  const PerturbParams p = RandomizeParams{}.Draw(base, 0.1, 42);
  EXPECT_EQ(p.pose_noise, 0.05);
  EXPECT_EQ(p.action_delay, 0.0);
}

TEST(Randomize, DrawsStayInTheirRangesAndRepeatPerSeed) {
  for (bool joint : {false, true}) {
    const RandomizeParams r = Ranges(joint);
    ASSERT_EQ(r.Validate(0.1), "");
    int nominal = 0;
    for (std::uint64_t seed = 0; seed < 2000; ++seed) {
      const PerturbParams p = r.Draw(PerturbParams{}, 0.1, seed);
      EXPECT_EQ(p.Validate(0.1), "") << seed;
      EXPECT_LE(p.action_delay, 0.2 + 1e-12);
      EXPECT_LE(p.steer_lag, 0.3);
      EXPECT_LE(std::abs(p.steer_bias_deg), 1.0);
      EXPECT_GE(p.wheelbase_scale, 0.9);
      EXPECT_LE(p.wheelbase_scale, 1.2);
      const PerturbParams again = r.Draw(PerturbParams{}, 0.1, seed);
      EXPECT_EQ(p.steer_lag, again.steer_lag);
      EXPECT_EQ(p.pose_noise, again.pose_noise);
      nominal += p.steer_lag == 0.0 && p.pose_noise == 0.0;
    }
    EXPECT_NEAR(nominal / 2000.0, 0.2, 0.03) << "share of episodes left in the base world";
  }
}

TEST(Randomize, JointDrawsMakeTheCombinedWorldMoreCommon) {
  auto share = [](bool joint) {
    const RandomizeParams r = Ranges(joint);
    int hard = 0;
    for (std::uint64_t seed = 0; seed < 4000; ++seed) {
      const PerturbParams p = r.Draw(PerturbParams{}, 0.1, seed);
      hard += p.action_delay >= 0.1 - 1e-9 && p.steer_lag >= 0.1 && p.pose_noise >= 0.1 && p.wheelbase_scale >= 1.1;
    }
    return hard / 4000.0;
  };
  // Measured: 5.0 % independent, 7.5 % joint (of which 20 % of episodes are nominal).
  EXPECT_LT(share(false), 0.06);
  EXPECT_GT(share(true), 1.3 * share(false));
}

}  // namespace
}  // namespace pf
