#include "control/pure_pursuit.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/error.h"
#include "support/closed_loop.h"

namespace pf {
namespace {

PathFollowEnv MakeEnv() { return PathFollowEnv(VehicleParams{}, EnvParams{}, PathGenParams{}); }

TEST(PurePursuit, StraightPathGivesZeroSteering) {
  PathFollowEnv env = MakeEnv();
  env.Reset(testpaths::Straight(200, 10.0));
  PurePursuitController c(PurePursuitParams{});
  const testpaths::Drive d = testpaths::Run(env, c);
  EXPECT_EQ(d.end, EndReason::kPathCompleted);
  for (std::size_t k = 0; k < d.actions.size(); ++k) {
    ASSERT_NEAR(d.actions[k][0], 0.0, 1e-12) << k;
    ASSERT_LT(d.cte[k], 1e-9) << k;
  }
}

TEST(PurePursuit, LawByHand) {
  // The car on y = 0 heading +x; the look-ahead point on the path 1 m to the
  // left: delta = atan2(2 L sin(alpha), distance).
  PathFollowEnv env = MakeEnv();
  env.Reset(testpaths::StepAside(1.0, 5.0));
  PurePursuitParams p;
  p.k = 0.0;
  p.lfc = 6.0;
  PurePursuitController c(p);
  while (env.state().x < 22.0) env.Step({0.0, 0.0});
  const VehicleState& st = env.state();
  double tx, ty;
  env.path().PointAt(env.projection().s + 6.0, &tx, &ty);
  const double alpha = std::atan2(ty - st.y, tx - st.x) - st.theta;
  const double want = std::atan2(2 * 2.7 * std::sin(alpha), std::hypot(tx - st.x, ty - st.y));
  EXPECT_NEAR(c.Act(env.control_input())[0] * env.vehicle_params().max_steer(), want, 1e-12);
  EXPECT_GT(want, 0.0);
}

TEST(PurePursuit, CircleConvergesNearTheSteadyState) {
  // Pure pursuit cuts the corner: its steady circle through the look-ahead
  // point is a little tighter than the path, so delta is a little above
  // atan(L kappa) and the rear axle runs inside.
  for (double kappa : {0.05, -0.05, 0.1, -0.1}) {
    PathFollowEnv env = MakeEnv();
    env.Reset(testpaths::Circle(kappa, 300.0, 8.0));
    PurePursuitController c(PurePursuitParams{});
    const testpaths::Drive d = testpaths::Run(env, c, 300);
    ASSERT_EQ(d.states.size(), 300u);
    const double want = std::atan(2.7 * kappa);
    for (std::size_t k = 200; k < 300; ++k) {
      EXPECT_NEAR(d.states[k].delta, want, 0.05 * std::abs(want)) << kappa << " step " << k;
      EXPECT_LT(d.cte[k], 0.5) << kappa << " step " << k;
    }
  }
}

TEST(PurePursuit, TunedDefaultsCompleteTrainingTracks) {
  // The textbook look-ahead (k = 0.1 s, lfc = 2 m) leaves most fast tracks;
  // the tuned defaults complete them. Training seeds only.
  PathFollowEnv env = MakeEnv();
  PurePursuitController tuned(PurePursuitParams{});
  PurePursuitParams textbook;
  textbook.k = 0.1;
  textbook.lfc = 2.0;
  PurePursuitController old(textbook);
  int textbook_failures = 0;
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    env.Reset(seed);
    const testpaths::Drive d = testpaths::Run(env, tuned);
    EXPECT_EQ(d.end, EndReason::kPathCompleted) << "seed " << seed;
    EXPECT_LT(testpaths::Mean(d.cte, 0, d.cte.size()), 0.35) << "seed " << seed;
    env.Reset(seed);
    textbook_failures += testpaths::Run(env, old).end != EndReason::kPathCompleted;
  }
  EXPECT_GE(textbook_failures, 4);
}

TEST(PurePursuit, ValidateNamesTheKey) {
  PurePursuitParams p;
  EXPECT_EQ(p.Validate(), "");
  p.lfc = 0.0;
  EXPECT_NE(p.Validate().find("pure_pursuit.lfc"), std::string::npos) << p.Validate();
  EXPECT_THROW(PurePursuitController{p}, Error);
}

}  // namespace
}  // namespace pf
