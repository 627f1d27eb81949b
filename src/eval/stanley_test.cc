#include "control/stanley.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/error.h"
#include "support/closed_loop.h"

namespace pf {
namespace {

PathFollowEnv MakeEnv() { return PathFollowEnv(VehicleParams{}, EnvParams{}, PathGenParams{}); }

StanleyParams Textbook() {
  StanleyParams p;
  p.k = 0.5;
  p.k_soft = 0.0;
  p.k_heading = 1.0;
  p.offset_compensation = 0.0;
  p.k_ff = 0.0;
  p.discrete_heading = 0.0;
  return p;
}

TEST(Stanley, StraightPathGivesZeroSteering) {
  for (const StanleyParams& p : {StanleyParams{}, Textbook()}) {
    PathFollowEnv env = MakeEnv();
    env.Reset(testpaths::Straight(200, 10.0));
    StanleyController c(p);
    const testpaths::Drive d = testpaths::Run(env, c);
    EXPECT_EQ(d.end, EndReason::kPathCompleted);
    for (std::size_t k = 0; k < d.actions.size(); ++k) {
      ASSERT_EQ(d.actions[k][0], 0.0) << k;
      ASSERT_EQ(d.states[k].delta, 0.0) << k;
      ASSERT_LT(d.cte[k], 1e-9) << k;
    }
  }
}

TEST(Stanley, TextbookLawByHand) {
  // After a left lane change of 1 m the car (still on y = 0, heading +x) is
  // right of the path: steer left by atan2(k e, v) (heading error 0 on the
  // straight part beyond the change).
  PathFollowEnv env = MakeEnv();
  env.Reset(testpaths::StepAside(1.0, 5.0));
  StanleyController c(Textbook());
  // Drive straight until the front axle is beyond the lane change.
  while (env.state().x + 2.7 < 25.0) env.Step({0.0, 0.0});
  const VehicleState& st = env.state();
  const double e = 1.0 - st.y;  // path is left of the front axle
  const double expected = std::atan2(0.5 * e, st.v);
  const Action a = c.Act(env.control_input());
  EXPECT_NEAR(a[0] * env.vehicle_params().max_steer(), expected, 1e-9);
  EXPECT_GT(a[0], 0.0);

  PathFollowEnv env2 = MakeEnv();
  env2.Reset(testpaths::StepAside(-1.0, 5.0));  // to the right: steer right
  while (env2.state().x + 2.7 < 25.0) env2.Step({0.0, 0.0});
  EXPECT_LT(c.Act(env2.control_input())[0], 0.0);
}

// On a circle the controller converges to the steady state
// delta = atan(L kappa), for left and right turns.
void ExpectSteadyState(const StanleyParams& p, double kappa, double v, double cte_max, double rel_tol) {
  PathFollowEnv env = MakeEnv();
  env.Reset(testpaths::Circle(kappa, 300.0, v));
  StanleyController c(p);
  const testpaths::Drive d = testpaths::Run(env, c, 300);
  ASSERT_EQ(d.states.size(), 300u);
  const double want = std::atan(2.7 * kappa);
  for (std::size_t k = 200; k < 300; ++k) {
    EXPECT_NEAR(d.states[k].delta, want, rel_tol * std::abs(want)) << "kappa " << kappa << " step " << k;
    EXPECT_LT(d.cte[k], cte_max) << "kappa " << kappa << " step " << k;
  }
}

TEST(Stanley, CircleConvergesToTheSteadyState) {
  for (double kappa : {0.05, -0.05, 0.1, -0.1}) {
    // Textbook: the front axle tracks the path, the rear axle runs about
    // L^2 kappa / 2 inside it; without the discrete-time heading the angle
    // is a few per cent off.
    ExpectSteadyState(Textbook(), kappa, 8.0, 0.6 * 2.7 * 2.7 * std::abs(kappa) + 0.01, 0.05);
    // Tuned defaults (offset_compensation 0.9): about a tenth of that.
    ExpectSteadyState(StanleyParams{}, kappa, 8.0, 0.1 * 2.7 * 2.7 * std::abs(kappa) + 0.01, 0.02);
    // With the full offset compensation the rear axle tracks the path.
    StanleyParams comp;
    comp.offset_compensation = 1.0;
    ExpectSteadyState(comp, kappa, 8.0, 0.01, 0.02);
  }
}

TEST(Stanley, CompletesTrainingTracks) {
  // Training seeds only (tests never look at the test tracks).
  PathFollowEnv env = MakeEnv();
  StanleyController c(StanleyParams{});
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    env.Reset(seed);
    const testpaths::Drive d = testpaths::Run(env, c);
    EXPECT_EQ(d.end, EndReason::kPathCompleted) << "seed " << seed;
    EXPECT_LT(testpaths::Mean(d.cte, 0, d.cte.size()), 0.25) << "seed " << seed;
  }
}

TEST(Stanley, ValidateNamesTheKey) {
  StanleyParams p;
  EXPECT_EQ(p.Validate(), "");
  p.k = -1.0;
  EXPECT_NE(p.Validate().find("stanley.k = "), std::string::npos) << p.Validate();
  p = StanleyParams{};
  p.preview_time = 9.0;
  EXPECT_NE(p.Validate().find("stanley.preview_time"), std::string::npos) << p.Validate();
  p = StanleyParams{};
  p.speed.kp = -1.0;
  EXPECT_NE(p.Validate().find("stanley.speed_kp"), std::string::npos) << p.Validate();
  p = StanleyParams{};
  p.curvature_window = 0.0;
  EXPECT_THROW(StanleyController{p}, Error);
}

}  // namespace
}  // namespace pf
