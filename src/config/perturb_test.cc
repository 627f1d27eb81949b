// The perturbed world: dead time, lags, misalignment, sensor noise and a
// different true wheelbase, each checked against its definition
// (docs/robustness.md).
#include <cmath>

#include <gtest/gtest.h>

#include "agent/policy.h"
#include "common/error.h"
#include "config/config.h"
#include "config/controller_factory.h"
#include "env/env.h"
#include "eval/evaluate.h"

namespace pf {
namespace {

PathFollowEnv MakePerturbedEnv(const PerturbParams& p) {
  return PathFollowEnv(VehicleParams{}, EnvParams{}, PathGenParams{}, p);
}

// A controller whose actions are a fixed function of the step index, so the
// computed sequence is known without reading the env.
class ScriptedController : public Controller {
 public:
  std::string name() const override { return "scripted"; }
  void Reset(const ControlInput&) override { k_ = 0; }
  Action Act(const ControlInput&) override {
    ++k_;
    return {0.02 * std::sin(0.37 * k_), 0.2 * std::cos(0.21 * k_)};
  }

 private:
  int k_ = 0;
};

// A straight path long enough for a few seconds at 5 m/s.
Path Straight() {
  Path p;
  for (int i = 0; i <= 200; ++i) {
    p.x.push_back(i);
    p.y.push_back(0.0);
    p.v_ref.push_back(5.0);
  }
  p.ComputeArcLength();
  return p;
}

TEST(Perturb, DelayAppliesTheComputedActionsShiftedByWholeSteps) {
  PerturbParams p;
  p.action_delay = 0.3;  // 3 steps of 0.1 s
  PathFollowEnv env = MakePerturbedEnv(p);
  env.Reset(Straight());
  ScriptedController c;
  const TrackResult r = RunEpisode(env, c, /*keep_log=*/true);
  ASSERT_GT(r.log.size(), 10u);
  for (std::size_t k = 0; k < r.log.size(); ++k) {
    if (k < 3) {
      EXPECT_EQ(r.log[k].applied_a0, 0.0);
      EXPECT_EQ(r.log[k].applied_a1, 0.0);
    } else {
      EXPECT_EQ(r.log[k].applied_a0, r.log[k - 3].a0) << "step " << k;
      EXPECT_EQ(r.log[k].applied_a1, r.log[k - 3].a1) << "step " << k;
    }
  }
}

TEST(Perturb, ZeroDelayAppliesTheActionAtOnce) {
  PathFollowEnv env = MakePerturbedEnv(PerturbParams{});
  env.Reset(Straight());
  ScriptedController c;
  const TrackResult r = RunEpisode(env, c, true);
  for (const StepRecord& s : r.log) {
    EXPECT_EQ(s.applied_a0, s.a0);
    EXPECT_EQ(s.applied_a1, s.a1);
  }
}

TEST(Perturb, DelayMustBeAWholeNumberOfSteps) {
  PerturbParams p;
  p.action_delay = 0.05;
  EXPECT_THROW(MakePerturbedEnv(p), Error);
  EXPECT_NE(p.Validate(0.1).find("perturb.action_delay"), std::string::npos);
}

TEST(Perturb, SteeringLagStepResponseIsTheFirstOrderSolution) {
  PerturbParams p;
  p.steer_lag = 0.25;
  PathFollowEnv env = MakePerturbedEnv(p);
  env.Reset(Straight());
  // 0.02 rad is reached within one step's rate limit (40 deg/s * 0.1 s), so
  // the rate-limited command is a step at t = 0.
  const double target = 0.02;
  const double a0 = target / env.vehicle_params().max_steer();
  for (int k = 1; k <= 12; ++k) {
    env.Step({a0, 0.0});
    const double want = target * (1.0 - std::exp(-k * 0.1 / p.steer_lag));
    EXPECT_NEAR(env.state().delta, want, 1e-12) << "step " << k;
  }
}

TEST(Perturb, AccelLagStepResponseIsTheFirstOrderSolution) {
  PerturbParams p;
  p.accel_lag = 0.2;
  PathFollowEnv env = MakePerturbedEnv(p);
  env.Reset(Straight());
  double v = 5.0;
  for (int k = 1; k <= 10; ++k) {
    env.Step({0.0, 0.5});  // 2.5 m/s^2
    v += 2.5 * (1.0 - std::exp(-k * 0.1 / p.accel_lag)) * 0.1;
    EXPECT_NEAR(env.state().v, v, 1e-12) << "step " << k;
  }
}

TEST(Perturb, SteeringBiasTurnsTheCarWhileTheWheelReadsStraight) {
  PerturbParams p;
  p.steer_bias_deg = 1.0;
  PathFollowEnv env = MakePerturbedEnv(p);
  env.Reset(Straight());
  for (int k = 0; k < 10; ++k) env.Step({0.0, 0.0});
  EXPECT_EQ(env.state().delta, 0.0);
  EXPECT_EQ(env.estimated_state().delta, 0.0);
  EXPECT_GT(env.state().theta, 0.0);  // a positive bias turns left
  EXPECT_GT(env.state().y, 0.0);
}

TEST(Perturb, LongerTrueWheelbaseTurnsLess) {
  PerturbParams p;
  p.wheelbase_scale = 1.2;
  PathFollowEnv nominal = MakePerturbedEnv(PerturbParams{}), longer = MakePerturbedEnv(p);
  nominal.Reset(Straight());
  longer.Reset(Straight());
  for (int k = 0; k < 10; ++k) {
    nominal.Step({0.2, 0.0});
    longer.Step({0.2, 0.0});
  }
  EXPECT_NEAR(longer.state().theta, nominal.state().theta / 1.2, 1e-12);
  EXPECT_EQ(longer.vehicle_params().wheelbase, VehicleParams{}.wheelbase);  // controllers keep the nominal one
  EXPECT_EQ(longer.control_input().vehicle.wheelbase, VehicleParams{}.wheelbase);
}

TEST(Perturb, NoiseIsReproducibleAndOnlyInTheEstimate) {
  PerturbParams p;
  p.pose_noise = 0.1;
  p.heading_noise = 0.01;
  p.speed_noise = 0.1;
  p.seed = 7;
  auto run = [&](const PerturbParams& q) {
    PathFollowEnv env = MakePerturbedEnv(q);
    env.Reset(Straight());
    ScriptedController c;
    return RunEpisode(env, c, true);
  };
  const TrackResult a = run(p), b = run(p);
  ASSERT_EQ(a.log.size(), b.log.size());
  for (std::size_t k = 0; k < a.log.size(); ++k) {
    EXPECT_EQ(a.log[k].est_x, b.log[k].est_x);
    EXPECT_EQ(a.log[k].est_theta, b.log[k].est_theta);
  }
  PerturbParams other = p;
  other.seed = 8;
  const TrackResult c = run(other);
  EXPECT_NE(a.log[5].est_x, c.log[5].est_x);
  // The scripted actions do not depend on the estimate, so the true
  // trajectory, the cte and the reward are those of the noise-free world.
  const TrackResult clean = run(PerturbParams{});
  ASSERT_EQ(a.log.size(), clean.log.size());
  double spread = 0.0;
  for (std::size_t k = 0; k < a.log.size(); ++k) {
    EXPECT_EQ(a.log[k].x, clean.log[k].x);
    EXPECT_EQ(a.log[k].cte, clean.log[k].cte);
    EXPECT_EQ(a.log[k].reward, clean.log[k].reward);
    spread += std::abs(a.log[k].est_x - a.log[k].x);
  }
  spread /= static_cast<double>(a.log.size());
  EXPECT_NEAR(spread, 0.1 * std::sqrt(2.0 / M_PI), 0.02);  // mean |N(0, 0.1^2)|
}

TEST(Perturb, ObservationIsBuiltFromTheEstimate) {
  PerturbParams p;
  p.pose_noise = 0.5;
  PathFollowEnv env = MakePerturbedEnv(p), clean = MakePerturbedEnv(PerturbParams{});
  env.Reset(Straight());
  clean.Reset(Straight());
  env.Step({0.0, 0.0});
  clean.Step({0.0, 0.0});
  const double est_y = env.estimated_state().y;
  EXPECT_NE(est_y, env.state().y);
  // The first look-ahead waypoint's lateral offset (heading 0: just -y).
  EXPECT_NEAR(env.observation()[1], -est_y, 1e-9);
  EXPECT_NEAR(clean.observation()[1], 0.0, 1e-12);
}

TEST(Perturb, ActionHistoryHoldsTheLastClippedActionsNewestFirst) {
  EnvParams ep;
  ep.action_history = 3;
  PathFollowEnv env(VehicleParams{}, ep, PathGenParams{});
  env.Reset(Straight());
  EXPECT_EQ(env.action_history_size(), 6);
  env.Step({0.1, 0.2});
  env.Step({0.3, 2.0});  // clipped to 1
  EXPECT_EQ(env.action_history()[0], 0.3);
  EXPECT_EQ(env.action_history()[1], 1.0);
  EXPECT_EQ(env.action_history()[2], 0.1);
  EXPECT_EQ(env.action_history()[3], 0.2);
  EXPECT_EQ(env.action_history()[4], 0.0);
  env.Reset(Straight());
  EXPECT_EQ(env.action_history()[0], 0.0);
}

TEST(Perturb, DelayCompensationRestoresTheMpcUnderDeadTime) {
  PerturbParams p;
  p.action_delay = 0.2;
  Config cfg;
  cfg.perturb = p;
  PathFollowEnv env = MakeEnv(cfg);
  EvalParams tracks;
  tracks.tracks = 2;
  auto plain = MakeController("mpc", cfg);
  cfg.mpc.delay_compensation = 0.2;
  auto compensated = MakeController("mpc", cfg);
  const EvalResult a = EvaluateOnSeeds(*plain, env, tracks, false);
  const EvalResult b = EvaluateOnSeeds(*compensated, env, tracks, false);
  EXPECT_LT(CompletedTracks(a), 2);
  EXPECT_EQ(CompletedTracks(b), 2);
}

// On a car that is exactly the nominal model, the predictor is exact: the
// observation the compensated policy acts on is the one the car produces
// when the command arrives, d steps later.
TEST(Perturb, PolicyDelayCompensationActsOnTheObservationTheCarWillHave) {
  constexpr int kDelaySteps = 2;
  PerturbParams p;
  p.action_delay = kDelaySteps * VehicleParams{}.dt;
  PathFollowEnv env = MakePerturbedEnv(p);
  PolicyParams dc;
  dc.delay_compensation = p.action_delay;
  PolicyController policy(std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/policy.safetensors", dc);
  env.Reset(1'000'000'000'000ULL);
  policy.Reset(env.control_input());
  std::vector<Observation> acted_on, seen;
  for (int k = 0; k < 200 && !env.done(); ++k) {
    seen.push_back(env.observation());
    const Action a = policy.Act(env.control_input());
    acted_on.push_back(policy.acted_on());
    env.Step(a);
  }
  ASSERT_GT(seen.size(), 100u);
  for (std::size_t k = 0; k + kDelaySteps < seen.size(); ++k)
    for (int i = 0; i < kObsSize; ++i)
      ASSERT_NEAR(acted_on[k][i], seen[k + kDelaySteps][i], 1e-9) << "step " << k << " entry " << i;
}

TEST(Perturb, DelayCompensationRestoresThePolicyUnderDeadTime) {
  Config cfg;
  cfg.perturb.action_delay = 0.1;
  PathFollowEnv env = MakeEnv(cfg);
  EvalParams tracks;
  tracks.tracks = 3;
  const std::string file = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/policy.safetensors";
  PolicyController plain(file);
  PolicyParams dc;
  dc.delay_compensation = 0.1;
  PolicyController compensated(file, dc);
  EXPECT_LT(CompletedTracks(EvaluateOnSeeds(plain, env, tracks, false)), 2);
  EXPECT_EQ(CompletedTracks(EvaluateOnSeeds(compensated, env, tracks, false)), 3);
}

TEST(Perturb, PolicyDelayCompensationIsRangeChecked) {
  PolicyParams dc;
  dc.delay_compensation = -0.1;
  EXPECT_NE(dc.Validate(), "");
  dc.delay_compensation = 2.0;
  EXPECT_NE(dc.Validate(), "");
  dc.delay_compensation = 0.2;
  EXPECT_EQ(dc.Validate(), "");
}

}  // namespace
}  // namespace pf
