#include "env/env.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "common/error.h"

namespace pf {
namespace {

// A straight path along +x with waypoints every metre and constant v_ref.
Path StraightPath(int n, double v_ref) {
  Path p;
  for (int i = 0; i < n; ++i) {
    p.x.push_back(i);
    p.y.push_back(0.0);
    p.v_ref.push_back(v_ref);
  }
  p.ComputeArcLength();
  return p;
}

PathFollowEnv MakeEnv() { return PathFollowEnv(VehicleParams{}, EnvParams{}, PathGenParams{}); }

TEST(Env, ResetPutsTheCarOnTheFirstWaypoint) {
  PathFollowEnv env = MakeEnv();
  Path p;
  p.x = {1, 2, 3};
  p.y = {1, 2, 3};
  p.v_ref = {4, 5, 6};
  p.ComputeArcLength();
  env.Reset(p);
  EXPECT_DOUBLE_EQ(env.state().x, 1.0);
  EXPECT_DOUBLE_EQ(env.state().y, 1.0);
  EXPECT_DOUBLE_EQ(env.state().theta, M_PI / 4);
  EXPECT_DOUBLE_EQ(env.state().v, 4.0);
  EXPECT_DOUBLE_EQ(env.state().delta, 0.0);
  EXPECT_FALSE(env.done());
}

TEST(Env, ObservationLayoutByHand) {
  PathFollowEnv env = MakeEnv();
  env.Reset(StraightPath(30, 2.0));  // waypoints at x = 0..29
  // One step at 2 m/s straight: the car is at x = 0.2, s = 0.2.
  env.Step({0.0, 0.0});
  const Observation& o = env.observation();
  ASSERT_EQ(o.size(), 77u);
  // The first waypoint ahead of s = 0.2 is waypoint 1 (x = 1).
  for (int k = 0; k < 25; ++k) {
    EXPECT_NEAR(o[2 * k], (k + 1) - 0.2, 1e-12) << "x'" << k;
    EXPECT_NEAR(o[2 * k + 1], 0.0, 1e-12) << "y'" << k;
    EXPECT_NEAR(o[50 + k], 0.0, 1e-12) << "v - v_ref" << k;
  }
  EXPECT_DOUBLE_EQ(o[75], 2.0);
  EXPECT_DOUBLE_EQ(o[76], 0.0);
}

TEST(Env, ObservationIsInTheCarFrameAndPadsAtTheEnd) {
  PathFollowEnv env = MakeEnv();
  // Path along +y: in the car frame (heading +y) waypoints lie straight ahead.
  Path p;
  for (int i = 0; i < 10; ++i) {
    p.x.push_back(0.0);
    p.y.push_back(i);
    p.v_ref.push_back(1.0 + 0.1 * i);
  }
  p.ComputeArcLength();
  env.Reset(p);
  const Observation& o = env.observation();
  // At s = 0 the first waypoint ahead is waypoint 1; only 9 remain (1..9),
  // so waypoint 9 repeats for the other 16.
  for (int k = 0; k < 25; ++k) {
    const int i = std::min(k + 1, 9);
    EXPECT_NEAR(o[2 * k], i, 1e-12);
    EXPECT_NEAR(o[2 * k + 1], 0.0, 1e-12);
    EXPECT_NEAR(o[50 + k], 1.0 - (1.0 + 0.1 * i), 1e-12);
  }
  EXPECT_DOUBLE_EQ(o[75], 1.0);
}

TEST(Env, ExtendedLookaheadContinuesTheLastSegmentAtTheMeanSpacing) {
  EnvParams params;
  params.lookahead_past_end = "extend";
  PathFollowEnv env(VehicleParams{}, params, PathGenParams{});
  // A path that turns left onto +y for its last segment, spaced 2 m apart
  // (mean spacing of the 4 segments: 8 m / 4 = 2 m).
  Path p;
  p.x = {0, 2, 4, 6, 6};
  p.y = {0, 0, 0, 0, 2};
  p.v_ref = {3, 3, 3, 3, 5};
  p.ComputeArcLength();
  env.Reset(p);
  const Observation& o = env.observation();
  // Heading +x at the origin: waypoints 1..4 as they are, then (6, 2 + 2 m)
  // for the 5th, (6, 2 + 4 m) for the 6th, ... with the last v_ref.
  for (int k = 0; k < 25; ++k) {
    const double fx = k < 3 ? 2.0 * (k + 1) : 6.0;
    const double fy = k < 3 ? 0.0 : 2.0 + 2.0 * (k - 3);
    EXPECT_NEAR(o[2 * k], fx, 1e-12) << k;
    EXPECT_NEAR(o[2 * k + 1], fy, 1e-12) << k;
    EXPECT_NEAR(o[50 + k], k < 3 ? 0.0 : -2.0, 1e-12) << k;
  }
  // The default repeats the last waypoint: the paper's layout.
  PathFollowEnv repeat = MakeEnv();
  repeat.Reset(p);
  for (int k = 3; k < 25; ++k) EXPECT_NEAR(repeat.observation()[2 * k + 1], 2.0, 1e-12) << k;
}

TEST(Env, LookaheadPastEndIsRepeatOrExtend) {
  EnvParams params;
  params.lookahead_past_end = "mirror";
  EXPECT_NE(params.Validate().find("env.lookahead_past_end = \"mirror\""), std::string::npos) << params.Validate();
  params.lookahead_past_end = "extend";
  EXPECT_EQ(params.Validate(), "");
}

TEST(Env, LateralOffsetIsPositiveToTheLeft) {
  PathFollowEnv env = MakeEnv();
  env.Reset(StraightPath(40, 5.0));
  // Steer right for a while: the path then lies to the car's left.
  for (int i = 0; i < 5; ++i) env.Step({-1.0, 0.0});
  EXPECT_LT(env.state().y, 0.0);
  EXPECT_GT(env.observation()[1], 0.0);
}

TEST(Env, RewardBranches) {
  const RewardParams r;
  const double ms = 30 * kDegToRad;
  // On the path, at speed, no steering, no acceleration: the maximum 1.5.
  EXPECT_DOUBLE_EQ(PathFollowEnv::Reward(r, 0.0, 0.0, ms, 10, 10, 0.0), 1.5);
  // Each penalty.
  EXPECT_DOUBLE_EQ(PathFollowEnv::Reward(r, 0.1, 0.0, ms, 10, 10, 0.0), 1.5 - 0.08);
  EXPECT_DOUBLE_EQ(PathFollowEnv::Reward(r, 0.0, -ms / 2, ms, 10, 10, 0.0), 1.5 - 0.05);
  EXPECT_DOUBLE_EQ(PathFollowEnv::Reward(r, 0.0, 0.0, ms, 11, 10, 0.0), 1.5 - 0.08);
  EXPECT_DOUBLE_EQ(PathFollowEnv::Reward(r, 0.0, 0.0, ms, 10, 10, -0.5), 1.5 - 0.1);
  // cte over 0.2: -1 regardless of the rest (boundary 0.2 itself is not over).
  EXPECT_DOUBLE_EQ(PathFollowEnv::Reward(r, 0.21, ms, ms, 10, 10, 1.0), -1.0);
  EXPECT_DOUBLE_EQ(PathFollowEnv::Reward(r, 0.2, 0.0, ms, 10, 10, 0.0), 1.5 - 0.16);
  // Speed error over 25 %: an extra -1, in both branches.
  EXPECT_DOUBLE_EQ(PathFollowEnv::Reward(r, 0.0, 0.0, ms, 13, 10, 0.0), 1.5 - 0.8 * 0.3 - 1.0);
  EXPECT_DOUBLE_EQ(PathFollowEnv::Reward(r, 0.5, 0.0, ms, 7, 10, 0.0), -2.0);
}

TEST(Env, StepRewardUsesPostStepStateAndClippedAction) {
  PathFollowEnv env = MakeEnv();
  env.Reset(StraightPath(40, 10.0));
  const StepResult r = env.Step({0.0, 3.0});  // a[1] clipped to 1 => +5 m/s^2
  EXPECT_DOUBLE_EQ(env.last_action()[1], 1.0);
  EXPECT_DOUBLE_EQ(env.state().v, 10.5);
  EXPECT_NEAR(r.reward, 1.5 - 0.8 * 0.05 - 0.2 * 1.0, 1e-12);
}

TEST(Env, NonFiniteActionIsAnError) {
  PathFollowEnv env = MakeEnv();
  env.Reset(StraightPath(40, 5.0));
  EXPECT_THROW(env.Step({std::nan(""), 0.0}), Error);
  EXPECT_THROW(env.Step({0.0, std::numeric_limits<double>::infinity()}), Error);
  // The episode is still usable afterwards.
  EXPECT_NO_THROW(env.Step({0.0, 0.0}));
}

TEST(Env, CteTerminates) {
  PathFollowEnv env = MakeEnv();
  env.Reset(StraightPath(200, 10.0));
  StepResult r;
  while (!r.done()) r = env.Step({1.0, 0.0});
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.info.end_reason, EndReason::kCteExceeded);
  EXPECT_GE(r.info.cte, 2.0);
  EXPECT_THROW(env.Step({0.0, 0.0}), Error);
}

TEST(Env, StoppingTerminates) {
  PathFollowEnv env = MakeEnv();
  env.Reset(StraightPath(200, 1.0));
  StepResult r;
  while (!r.done()) r = env.Step({0.0, -1.0});
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.info.end_reason, EndReason::kStopped);
  EXPECT_LE(env.state().v, 0.0);
}

TEST(Env, ReachingTheEndTruncates) {
  PathFollowEnv env = MakeEnv();
  env.Reset(StraightPath(20, 5.0));
  StepResult r;
  while (!r.done()) r = env.Step({0.0, 0.0});
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.info.end_reason, EndReason::kPathCompleted);
  EXPECT_DOUBLE_EQ(r.info.progress, 1.0);
  EXPECT_EQ(env.steps(), 38);  // 19 m at 0.5 m per step: the 38th step reaches the last waypoint
}

TEST(Env, TimeLimitTruncates) {
  PathFollowEnv env = MakeEnv();
  env.Reset(StraightPath(101, 10.0));  // T_ref = 10 s => limit ceil(1.5 * 10 / 0.1) = 150
  EXPECT_EQ(env.time_limit_steps(), 150);
  StepResult r;
  // Slow down to about 2 m/s and crawl: the path takes too long.
  while (!r.done()) r = env.Step({0.0, env.state().v > 2.0 ? -1.0 : 0.0});
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.info.end_reason, EndReason::kTimeLimit);
  EXPECT_EQ(env.steps(), 150);
}

TEST(Env, SeededResetIsDeterministic) {
  PathFollowEnv a = MakeEnv(), b = MakeEnv();
  a.Reset(77);
  b.Reset(77);
  for (int i = 0; i < 50 && !a.done(); ++i) {
    const Action act = {0.3 * std::sin(0.1 * i), 0.1};
    const StepResult ra = a.Step(act), rb = b.Step(act);
    ASSERT_EQ(ra.reward, rb.reward);
    ASSERT_EQ(a.observation(), b.observation());
  }
}

TEST(Env, InvalidPathIsAnError) {
  PathFollowEnv env = MakeEnv();
  Path p;
  p.x = {0};
  p.y = {0};
  p.v_ref = {1};
  p.ComputeArcLength();
  EXPECT_THROW(env.Reset(p), Error);
}

TEST(Env, InvalidParamsAreAnError) {
  EnvParams ep;
  ep.cte_terminate = -1;
  EXPECT_THROW(PathFollowEnv(VehicleParams{}, ep, PathGenParams{}), Error);
}

// Before the first Reset there is no path: a controller given the input
// would project onto nothing (a crash in every classical controller).
TEST(Env, ControlInputBeforeTheFirstResetIsAnError) {
  PathFollowEnv env = MakeEnv();
  EXPECT_THROW(env.control_input(), Error);
  EXPECT_THROW(env.Reset(Path{}), Error);  // a refused path starts nothing
  EXPECT_THROW(env.control_input(), Error);
  env.Reset(StraightPath(20, 5.0));
  EXPECT_EQ(env.control_input().path.size(), 20u);
}

}  // namespace
}  // namespace pf
