#include "control/mpc.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "common/error.h"
#include "support/closed_loop.h"
#include "sim/vehicle.h"

namespace pf {
namespace {

PathFollowEnv MakeEnv() { return PathFollowEnv(VehicleParams{}, EnvParams{}, PathGenParams{}); }

// Drives an episode with the MPC and checks, at every step, that the plan
// respects the limits and is exactly the model of docs/environment.md, and that the env then
// does what the plan predicted. Counts the plan steps at each limit.
struct PlanCheck {
  int at_rate_limit = 0, at_accel_limit = 0, at_steer_limit = 0, steps = 0;
};

PlanCheck DriveAndCheckPlans(PathFollowEnv& env, MpcController& c, int max_steps) {
  PlanCheck pc;
  const VehicleParams& vp = env.vehicle_params();
  c.Reset(env.control_input());
  for (int k = 0; k < max_steps && !env.done(); ++k) {
    const Action a = c.Act(env.control_input());
    EXPECT_LE(std::abs(a[0]), 1.0);
    EXPECT_LE(std::abs(a[1]), 1.0);
    // After Act the plan has been shifted; its first state is the state the
    // env is about to reach. Check the shifted plan's remaining steps.
    const std::vector<MpcControl> u = c.planner().planned_controls();
    const std::vector<VehicleState> x = c.planner().planned_states();
    // The full horizon, or less near the path's end (mpc.plan_past_end).
    EXPECT_GE(u.size(), 1u);
    EXPECT_LE(static_cast<int>(u.size()), c.params().horizon);
    for (std::size_t i = 0; i + 1 < x.size(); ++i) {
      EXPECT_LE(std::abs(u[i].steer_rate), vp.max_steer_rate() * (1 + 1e-12)) << k << "/" << i;
      EXPECT_LE(std::abs(u[i].accel), vp.max_accel) << k << "/" << i;
      EXPECT_LE(std::abs(x[i].delta), vp.max_steer() * (1 + 1e-12)) << k << "/" << i;
      const VehicleState n = StepVehicle(vp, x[i], x[i].delta + u[i].steer_rate * vp.dt, u[i].accel);
      EXPECT_NEAR(n.x, x[i + 1].x, 1e-9);
      EXPECT_NEAR(n.y, x[i + 1].y, 1e-9);
      EXPECT_NEAR(n.theta, x[i + 1].theta, 1e-9);
      EXPECT_NEAR(n.v, x[i + 1].v, 1e-9);
      EXPECT_NEAR(n.delta, x[i + 1].delta, 1e-9);
      pc.at_rate_limit += std::abs(u[i].steer_rate) >= vp.max_steer_rate() * (1 - 1e-9);
      pc.at_accel_limit += std::abs(u[i].accel) >= vp.max_accel * (1 - 1e-9);
      pc.at_steer_limit += std::abs(x[i + 1].delta) >= vp.max_steer() * (1 - 1e-9);
    }
    const VehicleState predicted = x[0];
    env.Step(a);
    EXPECT_NEAR(env.state().x, predicted.x, 1e-9) << k;
    EXPECT_NEAR(env.state().y, predicted.y, 1e-9) << k;
    EXPECT_NEAR(env.state().delta, predicted.delta, 1e-9) << k;
    EXPECT_NEAR(env.state().v, predicted.v, 1e-9) << k;
    ++pc.steps;
  }
  return pc;
}

TEST(Mpc, StraightPathGivesZeroSteering) {
  PathFollowEnv env = MakeEnv();
  env.Reset(testpaths::Straight(200, 10.0));
  MpcController c(MpcParams{});
  const testpaths::Drive d = testpaths::Run(env, c);
  EXPECT_EQ(d.end, EndReason::kPathCompleted);
  for (std::size_t k = 0; k < d.actions.size(); ++k) {
    ASSERT_NEAR(d.actions[k][0], 0.0, 1e-12) << k;
    ASSERT_NEAR(d.actions[k][1], 0.0, 1e-12) << k;
    ASSERT_LT(d.cte[k], 1e-9) << k;
  }
}

TEST(Mpc, CircleConvergesToTheSteadyState) {
  for (double kappa : {0.05, -0.05, 0.1, -0.1, 1.0 / 7.0}) {
    PathFollowEnv env = MakeEnv();
    env.Reset(testpaths::Circle(kappa, 300.0, 8.0));
    MpcController c(MpcParams{});
    const testpaths::Drive d = testpaths::Run(env, c, 300);
    ASSERT_EQ(d.states.size(), 300u);
    const double want = std::atan(2.7 * kappa);
    // The MPC minimises the distance to the polyline at the sampled
    // positions, so the steering ripples a little with the phase of the
    // samples against the 1 m chords; on average it is the circle's.
    double mean = 0.0;
    for (std::size_t k = 100; k < 300; ++k) {
      mean += d.states[k].delta / 200.0;
      EXPECT_NEAR(d.states[k].delta, want, 0.35 * std::abs(want)) << kappa << " step " << k;
      // The polyline's chords lie up to 1/(8R) inside the circle.
      EXPECT_LT(d.cte[k], 0.02) << kappa << " step " << k;
    }
    EXPECT_NEAR(mean, want, 0.01 * std::abs(want)) << kappa;
  }
}

TEST(Mpc, SteersIntoATurnBeforeItStarts) {
  // Straight for 40 m, then a 20 m radius arc left or right, at 10 m/s: the
  // plan sees the arc coming and steers towards it (positive = left) before
  // the car reaches it, and never the other way.
  for (double kappa : {0.05, -0.05}) {
    PathFollowEnv env = MakeEnv();
    env.Reset(testpaths::StraightThenArc(40.0, kappa, 60.0, 10.0));
    MpcController c(MpcParams{});
    c.Reset(env.control_input());
    double first_turn_x = 1e9;
    while (!env.done() && env.state().x < 40.0) {
      const Action a = c.Act(env.control_input());
      EXPECT_GE(a[0] * kappa, -1e-4) << kappa << " x " << env.state().x;
      if (a[0] * kappa > 0.01 && first_turn_x > 1e8) first_turn_x = env.state().x;
      env.Step(a);
    }
    EXPECT_LT(first_turn_x, 40.0) << kappa;
    EXPECT_GT(first_turn_x, 30.0) << kappa;
  }
}

TEST(Mpc, PlansRespectTheLimitsAndAreTheModel) {
  // A 3 m lane change at 15 m/s drives the steering rate to its limit; a
  // jump of v_ref the acceleration; a 3 m radius circle (needs 42 deg) the
  // steering angle.
  MpcParams p;
  {
    PathFollowEnv env = MakeEnv();
    env.Reset(testpaths::StepAside(3.0, 15.0));
    MpcController c(p);
    const PlanCheck pc = DriveAndCheckPlans(env, c, 1000);
    EXPECT_GT(pc.at_rate_limit, 0);
  }
  {
    PathFollowEnv env = MakeEnv();
    Path path = testpaths::Straight(300, 5.0);
    for (std::size_t i = 40; i < path.size(); ++i) path.v_ref[i] = 15.0;
    env.Reset(path);
    MpcController c(p);
    const PlanCheck pc = DriveAndCheckPlans(env, c, 1000);
    EXPECT_GT(pc.at_accel_limit, 0);
  }
  {
    PathFollowEnv env = MakeEnv();
    env.Reset(testpaths::Circle(1.0 / 3.0, 60.0, 4.0, 0.5));
    MpcController c(p);
    const PlanCheck pc = DriveAndCheckPlans(env, c, 40);
    EXPECT_GT(pc.at_steer_limit, 0);
  }
}

TEST(Mpc, CompletesGeneratedTrainingTracksWithSmallCte) {
  // Training seeds only: two of the fastest of 0..49 (about 20.7 and
  // 20.6 m/s on average, 6-9 m curves), a medium and a slow one.
  PathFollowEnv env = MakeEnv();
  MpcController c(MpcParams{});
  for (std::uint64_t seed : {22u, 48u, 0u, 9u}) {
    env.Reset(seed);
    const testpaths::Drive d = testpaths::Run(env, c);
    EXPECT_EQ(d.end, EndReason::kPathCompleted) << "seed " << seed;
    EXPECT_EQ(d.progress, 1.0) << "seed " << seed;
    EXPECT_LT(testpaths::Mean(d.cte, 0, d.cte.size()), 0.02) << "seed " << seed;
    // The final step ends beyond the last waypoint (the env's cte there is
    // the distance to it); before that the car stays within a few cm.
    EXPECT_LT(*std::max_element(d.cte.begin(), d.cte.end() - 1), 0.1) << "seed " << seed;
  }
}

TEST(Mpc, SolveIsWarmStartedAndFast) {
  PathFollowEnv env = MakeEnv();
  env.Reset(std::uint64_t{22});
  MpcController c(MpcParams{});
  c.Reset(env.control_input());
  std::vector<double> secs;
  for (int k = 0; k < 100 && !env.done(); ++k) {
    env.Step(c.Act(env.control_input()));
    if (k > 0) {
      // The shifted plan is already nearly optimal.
      EXPECT_LE(c.stats().cost, c.stats().initial_cost + 1e-12);
      EXPECT_LE(c.stats().iterations, MpcParams{}.max_iterations);
    }
    secs.push_back(c.stats().solve_seconds);
  }
  std::nth_element(secs.begin(), secs.begin() + secs.size() / 2, secs.end());
  EXPECT_LT(secs[secs.size() / 2], 0.010);  // the real-time bound, with a wide margin here
}

TEST(Mpc, TheHorizonShrinksToTheTimeLeftToThePathsEnd) {
  const Path path = testpaths::Straight(100, 10.0);
  const VehicleParams vp;
  VehicleState x0;
  x0.v = 10.0;
  // 15 m before the end at 10 m/s: 1.5 s, 15 steps of 0.1 s (rounded up).
  x0.x = path.length() - 15.0;
  const std::size_t segment = path.SegmentAt(x0.x);
  MpcSolver shrinking(MpcParams{});
  shrinking.Solve(path, vp, x0, segment);
  EXPECT_NEAR(static_cast<double>(shrinking.plan().size()), 15.0, 1.0);
  EXPECT_EQ(shrinking.states().size(), shrinking.plan().size() + 1);
  MpcParams tail;
  tail.plan_past_end = 0.5;
  MpcSolver with_tail(tail);
  with_tail.Solve(path, vp, x0, segment);
  EXPECT_NEAR(static_cast<double>(with_tail.plan().size()), 20.0, 1.0);
  // Far from the end, or with plan_past_end >= horizon x dt, the full horizon.
  MpcParams full;
  full.plan_past_end = 3.0;
  MpcSolver never(full);
  never.Solve(path, vp, x0, segment);
  EXPECT_EQ(static_cast<int>(never.plan().size()), full.horizon);
  x0.x = 10.0;
  MpcSolver far(MpcParams{});
  far.Solve(path, vp, x0, path.SegmentAt(x0.x));
  EXPECT_EQ(static_cast<int>(far.plan().size()), MpcParams{}.horizon);
  // At the very end the plan keeps one step.
  x0.x = path.length() - 0.01;
  x0.v = 0.0;
  MpcSolver last(MpcParams{});
  last.Solve(path, vp, x0, path.segments() - 1);
  EXPECT_GE(last.plan().size(), 1u);
}

TEST(Mpc, ThePlanNeverBrakesTheCarToAStop) {
  // Across the path at walking pace, 1.5 m off it: braking to a standstill
  // would keep the error from growing, but a stopped car ends the episode.
  const Path path = testpaths::Straight(100, 3.0);
  VehicleState x0;
  x0.x = 20.0;
  x0.y = 1.5;
  x0.theta = M_PI / 2;
  x0.v = 1.0;
  MpcSolver solver(MpcParams{});
  solver.Solve(path, VehicleParams{}, x0, path.SegmentAt(x0.x));
  for (const VehicleState& x : solver.states()) EXPECT_GE(x.v, 0.5 - 1e-12);
  // Slower than that already (a path with v_ref below 0.5 m/s): it may hold
  // its speed but not brake.
  const Path slow = testpaths::Straight(100, 0.2);
  x0 = VehicleState{};
  x0.v = 0.2;
  MpcSolver crawl(MpcParams{});
  crawl.Solve(slow, VehicleParams{}, x0, 0);
  for (const MpcControl& u : crawl.plan()) EXPECT_GE(u.accel, 0.0);
}

TEST(Mpc, ValidateNamesTheKey) {
  MpcParams p;
  EXPECT_EQ(p.Validate(), "");
  p.horizon = 0;
  EXPECT_EQ(p.Validate(), "mpc.horizon = 0: must be in [1, 200]");
  p = MpcParams{};
  p.w_cte = 0.0;
  EXPECT_NE(p.Validate().find("mpc.w_cte"), std::string::npos);
  p = MpcParams{};
  p.w_speed = -1.0;
  EXPECT_NE(p.Validate().find("mpc.w_speed"), std::string::npos);
  p = MpcParams{};
  p.max_iterations = 0;
  EXPECT_NE(p.Validate().find("mpc.max_iterations"), std::string::npos);
  EXPECT_THROW(MpcController{p}, Error);
  p = MpcParams{};
  p.plan_past_end = -0.1;
  EXPECT_EQ(p.Validate(), "mpc.plan_past_end = -0.1: must be in [0, 20] s");
}

}  // namespace
}  // namespace pf
