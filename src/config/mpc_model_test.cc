// The MPC's prediction models (control/mpc_model.h): exact when told the
// true car, Jacobians that match finite differences, a solve that allocates
// nothing after the first, and the actuator-aware MPC on the conditions it
// was built for.
#include <algorithm>
#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "common/rng.h"
#include "config/config.h"
#include "control/mpc.h"
#include "control/mpc_dynamic.h"
#include "control/mpc_kinematic_lag.h"
#include "eval/evaluate.h"
#include "support/alloc_counter.h"

namespace pf {
namespace {

struct World {
  const char* name;
  const char* model;
  double delay, steer_lag, accel_lag;
  bool dynamic;
};

// Each world's true car, told to the MPC exactly; no sensor noise.
const World kWorlds[] = {
    {"kinematic", "kinematic", 0.0, 0.0, 0.0, false},
    {"kinematic_dead_time", "kinematic", 0.2, 0.0, 0.0, false},
    {"lag", "kinematic", 0.0, 0.27, 0.1, false},
    {"autoware_actuator", "kinematic", 0.2, 0.27, 0.1, false},
    {"steer_lag_only", "kinematic", 0.1, 0.3, 0.0, false},
    {"dynamic", "dynamic", 0.0, 0.0, 0.0, true},
    {"dynamic_lags", "dynamic", 0.2, 0.27, 0.1, true},
};

Config ConfigOf(const World& w) {
  Config cfg;
  cfg.perturb.action_delay = w.delay;
  cfg.perturb.steer_lag = w.steer_lag;
  cfg.perturb.accel_lag = w.accel_lag;
  cfg.mpc.delay_compensation = w.delay;
  cfg.mpc.steer_lag = w.steer_lag;
  cfg.mpc.accel_lag = w.accel_lag;
  cfg.mpc.model = w.model;
  if (w.dynamic) {
    cfg.vehicle.model = "dynamic";
    cfg.path.max_lateral_accel = 0.5 * 9.81;
  }
  EXPECT_EQ(cfg.Validate(), "");
  return cfg;
}

class TrueModel : public ::testing::TestWithParam<World> {};

// Drives up to `max_steps` steps of the world's first test track with its
// MPC; `send(own, k)` is the command sent at step k (the MPC is told it,
// Controller::Sent, when it is not its own). Returns the worst difference
// between the model's one-step prediction and the simulator's next state,
// and the steps driven in `steps`.
double WorstOneStepError(const World& w, int max_steps, const std::function<Action(const Action&, int)>& send,
                         int* steps, const char* estimator = "measured") {
  Config cfg = ConfigOf(w);
  cfg.mpc.estimator = estimator;
  PathFollowEnv env = MakeEnv(cfg);
  env.Reset(cfg.eval.first_seed);
  MpcController mpc(cfg.mpc);
  mpc.Reset(env.control_input());
  double worst = 0.0;
  for (*steps = 0; *steps < max_steps && !env.done(); ++*steps) {
    const Action own = mpc.Act(env.control_input());
    const Action sent = send ? send(own, *steps) : own;
    if (send) mpc.Sent(sent);
    const VehicleState predicted = mpc.planner().predicted_next();
    env.Step(sent);
    const VehicleState& s = env.state();
    for (const auto& [got, want] : {std::pair{predicted.x, s.x}, {predicted.y, s.y}, {predicted.theta, s.theta},
                                     {predicted.v, s.v}, {predicted.delta, s.delta}})
      worst = std::max(worst, std::abs(got - want));
  }
  return worst;
}

// After every Act the model's prediction of the state the car reaches in
// this step is the simulator's next state, to rounding: the prediction
// model, its tracking of the actuator's internal state and the dead-time
// predictor are the simulator's when told its true values, planning from
// the measured estimate or from the Kalman filter (whose innovations are
// then zero). (The tracked
// state predicts the step the command *applied now* makes, so the check
// holds from the first step.)
TEST_P(TrueModel, PredictsTheSimulatorsNextStateExactly) {
  for (const char* estimator : {"measured", "kalman"}) {
    int steps = 0;
    const double worst = WorstOneStepError(GetParam(), 400, nullptr, &steps, estimator);
    EXPECT_GT(steps, 100);
    EXPECT_LE(worst, 1e-12) << GetParam().name << ", " << estimator << ": worst one-step prediction error over "
                            << steps << " steps";
  }
}

// When something between the MPC and the car changes its command (a
// residual policy's correction, agent/residual.h) and the MPC is told the
// command sent (Controller::Sent), its tracking and dead-time prediction
// follow the sent commands: the one-step prediction is still exact.
TEST_P(TrueModel, PredictsThroughTheCommandsSentInstead) {
  for (const char* estimator : {"measured", "kalman"}) {
    int steps = 0;
    const double worst = WorstOneStepError(
        GetParam(), 300,
        [](const Action& own, int k) {
          return Action{std::clamp(own[0] + 0.1 * std::sin(0.3 * k), -1.0, 1.0),
                        std::clamp(own[1] - 0.1 * std::cos(0.2 * k), -1.0, 1.0)};
        },
        &steps, estimator);
    EXPECT_GT(steps, 100);
    EXPECT_LE(worst, 1e-12) << GetParam().name << ", " << estimator << ": worst one-step prediction error over "
                            << steps << " steps";
  }
}

// Driven to the end, each world's MPC completes the tracks it is told the
// truth about, centimetres from the path. (Test tracks 3 and 4: under the
// "autoware" actuator tracks 2 and 8 leave the road within their first
// 15 m whatever the controller does, full lock included: the car starts at
// speed into a curve it cannot react to within 0.2 s of dead time and a
// 0.27 s steering lag; docs/controllers.md.)
TEST_P(TrueModel, CompletesTestTracksWhenToldTheTruth) {
  Config cfg = ConfigOf(GetParam());
  cfg.eval.first_seed += 2;
  cfg.eval.tracks = 2;
  PathFollowEnv env = MakeEnv(cfg);
  MpcController mpc(cfg.mpc);
  const EvalResult r = EvaluateOnSeeds(mpc, env, cfg.eval, false);
  for (const TrackResult& t : r.tracks) {
    EXPECT_EQ(EndReasonName(t.metrics.end_reason), std::string("path_completed")) << GetParam().name;
    EXPECT_LT(t.metrics.avg_cte, 0.05) << GetParam().name;
  }
}

INSTANTIATE_TEST_SUITE_P(Mpc, TrueModel, ::testing::ValuesIn(kWorlds),
                         [](const auto& info) { return std::string(info.param.name); });

// The goals of the actuator-aware MPC on two test tracks each (the full
// grids are in docs/controllers.md and docs/robustness.md): told the dead
// time and lags of "realistic" (not its noise and longer wheelbase), and on
// the wet dynamic road planning on the dynamic model.
TEST(MpcModel, CompletesRealisticWhenToldItsActuator) {
  Config cfg;
  for (const char* o : {"perturb.action_delay=0.1", "perturb.pose_noise=0.1", "perturb.heading_noise=0.01",
                        "perturb.steer_lag=0.1", "perturb.wheelbase_scale=1.1", "mpc.delay_compensation=0.1",
                        "mpc.steer_lag=0.1", "eval.tracks=2"})
    ApplyOverride(o, &cfg);
  ASSERT_EQ(cfg.Validate(), "");
  PathFollowEnv env = MakeEnv(cfg);
  MpcController mpc(cfg.mpc);
  const EvalResult r = EvaluateOnSeeds(mpc, env, cfg.eval, false);
  EXPECT_EQ(CompletedTracks(r), 2);
  EXPECT_LT(r.average.avg_cte, 0.25);
  // Without the lag in its model the same MPC drives farther from the path
  // (on the 10 test tracks it leaves the road on 2).
  cfg.mpc.steer_lag = 0.0;
  MpcController blind(cfg.mpc);
  EXPECT_GT(EvaluateOnSeeds(blind, env, cfg.eval, false).average.avg_cte, 1.3 * r.average.avg_cte);
}

TEST(MpcModel, TheDynamicModelDrivesTheWetRoad) {
  Config cfg;
  for (const char* o : {"vehicle.model=dynamic", "perturb.friction=0.6", "path.max_lateral_accel=2.943",
                        "mpc.model=dynamic", "mpc.friction=0.6", "eval.tracks=3"})
    ApplyOverride(o, &cfg);
  ASSERT_EQ(cfg.Validate(), "");
  PathFollowEnv env = MakeEnv(cfg);
  MpcController mpc(cfg.mpc);
  const EvalResult r = EvaluateOnSeeds(mpc, env, cfg.eval, false);
  EXPECT_EQ(CompletedTracks(r), 3);
  EXPECT_LT(r.average.avg_cte, 0.05);
  // The kinematic model fails some of them (docs/robustness.md: 3/10).
  cfg.mpc.model = "kinematic";
  MpcController kinematic(cfg.mpc);
  EXPECT_LT(CompletedTracks(EvaluateOnSeeds(kinematic, env, cfg.eval, false)), 3);
}

// The analytic Jacobians against central differences of Step, at random
// states and controls within the bounds.
template <class Model>
void ExpectJacobiansMatchDifferences(const Model& m, double tol) {
  using State = typename Model::State;
  Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    State x = State::Zero();
    for (int i = 0; i < Model::kStates; ++i) x[i] = rng.Uniform(-0.3, 0.3);
    x[2] = rng.Uniform(-3, 3);
    x[3] = rng.Uniform(3, 20);
    MpcVec2 lo, hi;
    m.Bounds(x, &lo, &hi);
    const MpcVec2 u(rng.Uniform(lo[0], hi[0]) * 0.9, rng.Uniform(lo[1], hi[1]) * 0.9);
    MpcJacobians<Model::kStates> j;
    m.Linearise(x, u, &j);
    for (int i = 0; i < Model::kStates + 2; ++i) {
      State xp = x, xm = x;
      MpcVec2 up = u, um = u;
      const double h = 1e-6;
      if (i < Model::kStates) xp[i] += h, xm[i] -= h;
      else up[i - Model::kStates] += h, um[i - Model::kStates] -= h;
      const State d = (m.Step(xp, up) - m.Step(xm, um)) / (2 * h);
      const auto col = i < Model::kStates ? State(j.A.col(i)) : State(j.B.col(i - Model::kStates));
      EXPECT_LE((d - col).cwiseAbs().maxCoeff(), tol) << "column " << i << " trial " << trial;
    }
  }
}

TEST(MpcModel, KinematicJacobiansMatchFiniteDifferences) {
  ExpectJacobiansMatchDifferences(KinematicModel(VehicleParams{}), 1e-7);
}
TEST(MpcModel, LagJacobiansMatchFiniteDifferences) {
  ExpectJacobiansMatchDifferences(KinematicLagModel(VehicleParams{}, 0.27, 0.1), 1e-7);
}
TEST(MpcModel, DynamicJacobiansMatchFiniteDifferences) {
  // Its Jacobians are forward differences themselves: within their own
  // truncation error of the central ones.
  VehicleParams vp;
  vp.model = "dynamic";
  ExpectJacobiansMatchDifferences(DynamicModel(vp, 0.27, 0.1, 1.0), 1e-4);
}

// The solver's workspace is sized once: after the first control step no
// Act allocates, for any model, with or without the Kalman filter.
TEST(MpcModel, ActAllocatesNothingAfterTheFirstStep) {
  for (const World& w : kWorlds)
  for (const char* estimator : {"measured", "kalman"}) {
    Config cfg = ConfigOf(w);
    cfg.mpc.estimator = estimator;
    PathFollowEnv env = MakeEnv(cfg);
    env.Reset(cfg.eval.first_seed);
    MpcController mpc(cfg.mpc);
    mpc.Reset(env.control_input());
    env.Step(mpc.Act(env.control_input()));
    long long in_act = 0;
    int steps = 0;
    for (; steps < 50 && !env.done(); ++steps) {
      const long long before = testing::HeapAllocations();
      const Action a = mpc.Act(env.control_input());
      in_act += testing::HeapAllocations() - before;
      env.Step(a);  // the environment may generate its path as it goes: not counted
    }
    EXPECT_EQ(steps, 50) << w.name << ", " << estimator;
    EXPECT_EQ(in_act, 0) << w.name << ", " << estimator << ": allocations in " << steps << " Act calls";
  }
}

// Every solve says why it stopped.
TEST(MpcModel, StatsSayWhyTheSolveStopped) {
  Config cfg;
  PathFollowEnv env = MakeEnv(cfg);
  env.Reset(cfg.eval.first_seed);
  MpcController mpc(cfg.mpc);
  mpc.Reset(env.control_input());
  int converged = 0, limit = 0;
  for (int k = 0; k < 100 && !env.done(); ++k) {
    env.Step(mpc.Act(env.control_input()));
    const MpcStats& s = mpc.stats();
    converged += s.termination == MpcTermination::kConverged;
    limit += s.termination == MpcTermination::kIterationLimit;
    EXPECT_EQ(s.message().rfind(MpcTerminationName(s.termination), 0), 0u) << s.message();
    if (s.termination == MpcTermination::kIterationLimit) {
      EXPECT_EQ(s.iterations, cfg.mpc.max_iterations);
    }
  }
  EXPECT_GT(converged + limit, 0);
}

TEST(MpcModel, ValidateNamesTheNewKeys) {
  MpcParams p;
  p.model = "bicycle";
  EXPECT_EQ(p.Validate(), "mpc.model = \"bicycle\": must be \"kinematic\" or \"dynamic\"");
  p = MpcParams{};
  p.steer_lag = -0.1;
  EXPECT_EQ(p.Validate(), "mpc.steer_lag = -0.1: must be in [0, 2] s");
  p = MpcParams{};
  p.accel_lag = 3;
  EXPECT_EQ(p.Validate(), "mpc.accel_lag = 3: must be in [0, 2] s");
  p = MpcParams{};
  p.friction = 0;
  EXPECT_EQ(p.Validate(), "mpc.friction = 0: must be in (0, 2]");
}

}  // namespace
}  // namespace pf
