// The runtime monitor (control/shield.h): each trigger fires on what it is
// about and not otherwise, the hand-back waits for release_steps clean steps
// under tightened envelopes, and a shield that never intervenes changes
// nothing. docs/safety.md.
#include "config/controller_factory.h"
#include "control/shield.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "agent/policy_file.h"
#include "common/error.h"
#include "common/rng.h"
#include "config/config.h"
#include "support/closed_loop.h"
#include "control/stanley.h"
#include "env/env.h"
#include "eval/evaluate.h"

namespace pf {
namespace {

PathFollowEnv MakeTestEnv() { return PathFollowEnv(VehicleParams{}, EnvParams{}, PathGenParams{}); }

// A driver whose action is given by a script of the step number: the
// simplest real Controller, so each trigger can be provoked on purpose.
class ScriptedController : public Controller {
 public:
  explicit ScriptedController(std::function<Action(int step)> script) : script_(std::move(script)) {}
  std::string name() const override { return "scripted"; }
  void Reset(const ControlInput&) override { step_ = 0; }
  Action Act(const ControlInput&) override { return script_(step_++); }

 private:
  std::function<Action(int)> script_;
  int step_ = 0;
};

// The proposal held over the whole horizon: the plain question "where does
// this action lead" for the trigger tests.
ShieldParams HeldOverHorizon() {
  ShieldParams p;
  p.out_of_distribution = false;
  p.hold_time = p.horizon;
  return p;
}

ShieldMonitor Monitor(const ShieldParams& p, std::optional<ObsStats> stats = std::nullopt) {
  return ShieldMonitor(p, std::move(stats), std::make_unique<StanleyController>(StanleyParams{}));
}

TEST(ShieldMonitor, NonFiniteActionTriggers) {
  PathFollowEnv env = MakeTestEnv();
  env.Reset(testpaths::Straight(200, 10.0));
  ShieldMonitor m = Monitor(HeldOverHorizon());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(m.Assess(env.control_input(), {nan, 0.0}, 1.0).triggers, kTriggerNonFinite);
  EXPECT_EQ(m.Assess(env.control_input(), {0.0, -inf}, 1.0).triggers, kTriggerNonFinite);
  EXPECT_EQ(m.Assess(env.control_input(), {0.0, 0.0}, 1.0).triggers, 0u);
}

TEST(ShieldMonitor, PredictedCteTriggersOnlyForADepartingAction) {
  PathFollowEnv env = MakeTestEnv();
  env.Reset(testpaths::Straight(200, 10.0));
  ShieldParams p = HeldOverHorizon();
  p.heading_envelope_deg = 180.0;  // only the cte envelope
  ShieldMonitor m = Monitor(p);
  // Straight ahead stays on the path; full lock at 10 m/s leaves it by
  // metres within the second.
  const ShieldAssessment keep = m.Assess(env.control_input(), {0.0, 0.0}, 1.0);
  EXPECT_EQ(keep.triggers, 0u);
  EXPECT_LT(keep.predicted_max_cte, 1e-9);
  const ShieldAssessment turn = m.Assess(env.control_input(), {1.0, 0.0}, 1.0);
  EXPECT_EQ(turn.triggers, kTriggerPredictedCte);
  EXPECT_GT(turn.predicted_max_cte, p.cte_envelope);
  // A gentle turn stays inside 1 m over one second but not with the
  // envelope tightened for the release.
  const Action gentle{0.08, 0.0};
  const ShieldAssessment full = m.Assess(env.control_input(), gentle, 1.0);
  ASSERT_GT(full.predicted_max_cte, 0.5 * p.cte_envelope);
  ASSERT_LT(full.predicted_max_cte, p.cte_envelope);
  EXPECT_EQ(full.triggers, 0u);
  EXPECT_EQ(m.Assess(env.control_input(), gentle, 0.5).triggers, kTriggerPredictedCte);
  // No prediction: only the current state is checked.
  p.horizon = 0.0;
  p.hold_time = 0.0;
  EXPECT_EQ(Monitor(p).Assess(env.control_input(), {1.0, 0.0}, 1.0).triggers, 0u);
}

TEST(ShieldMonitor, PredictionAsksWhetherTheCarCanBeKeptOnTheRoadAfterTheHold) {
  // On a 20 m radius circle, straight ahead for a whole second leaves the
  // 1 m envelope; held for 0.3 s and then steered by Stanley it stays
  // inside: no false alarm for a proposal a recovery can fix.
  PathFollowEnv env = MakeTestEnv();
  env.Reset(testpaths::Circle(1.0 / 20.0, 200, 8.0));
  ShieldParams p = HeldOverHorizon();
  const ShieldAssessment held = Monitor(p).Assess(env.control_input(), {0.0, 0.0}, 1.0);
  EXPECT_GT(held.predicted_max_cte, p.cte_envelope);
  EXPECT_NE(held.triggers & kTriggerPredictedCte, 0u);
  p.hold_time = 0.3;
  const ShieldAssessment recovered = Monitor(p).Assess(env.control_input(), {0.0, 0.0}, 1.0);
  EXPECT_LT(recovered.predicted_max_cte, p.cte_envelope);
  EXPECT_EQ(recovered.triggers, 0u);
  // Full lock the wrong way (right, on a left curve) for 0.8 s cannot be
  // recovered within the envelope.
  p.hold_time = 0.8;
  EXPECT_NE(Monitor(p).Assess(env.control_input(), {-1.0, 0.0}, 1.0).triggers & kTriggerPredictedCte, 0u);
}

TEST(ShieldMonitor, PredictedHeadingTriggers) {
  PathFollowEnv env = MakeTestEnv();
  env.Reset(testpaths::Straight(200, 10.0));
  ShieldParams p = HeldOverHorizon();
  p.cte_envelope = 100.0;  // only the heading envelope
  ShieldMonitor m = Monitor(p);
  const ShieldAssessment turn = m.Assess(env.control_input(), {1.0, 0.0}, 1.0);
  EXPECT_EQ(turn.triggers, kTriggerPredictedHeading);
  EXPECT_GT(turn.predicted_max_heading, p.heading_envelope_deg * kDegToRad);
  EXPECT_EQ(m.Assess(env.control_input(), {0.0, 0.0}, 1.0).triggers, 0u);
}

TEST(ShieldMonitor, PredictedStandstillTriggers) {
  PathFollowEnv env = MakeTestEnv();
  env.Reset(testpaths::Straight(200, 3.0));
  ShieldMonitor m = Monitor(HeldOverHorizon());
  // Full braking stops a 3 m/s car in 0.6 s; a light one does not within 1 s.
  EXPECT_EQ(m.Assess(env.control_input(), {0.0, -1.0}, 1.0).triggers, kTriggerPredictedStop);
  EXPECT_EQ(m.Assess(env.control_input(), {0.0, -0.4}, 1.0).triggers, 0u);
}

// Statistics of the observations of a car holding 10 m/s on a straight path.
ObsStats StraightAt10() {
  PathFollowEnv env = MakeTestEnv();
  env.Reset(testpaths::Straight(200, 10.0));
  std::vector<Observation> seen;
  while (!env.done()) {
    seen.push_back(env.observation());
    env.Step({0.0, 0.0});
  }
  return ComputeObsStats(seen.size(), [&](std::size_t i, Observation* o) { *o = seen[i]; }, "test");
}

TEST(ShieldMonitor, OutOfDistributionTriggersOnAnUnseenSpeed) {
  ShieldParams p = HeldOverHorizon();
  p.out_of_distribution = true;
  p.ood_margin = 0.25;
  ShieldMonitor m = Monitor(p, StraightAt10());
  ASSERT_TRUE(m.checks_distribution());
  PathFollowEnv env = MakeTestEnv();
  env.Reset(testpaths::Straight(200, 10.0));
  const ShieldAssessment seen = m.Assess(env.control_input(), {0.0, 0.0}, 1.0);
  EXPECT_EQ(seen.triggers, 0u);
  EXPECT_EQ(seen.ood_feature, -1);
  // The same path at 14 m/s: the speed feature lies far outside 10 m/s.
  env.Reset(testpaths::Straight(200, 14.0));
  const ShieldAssessment unseen = m.Assess(env.control_input(), {0.0, 0.0}, 1.0);
  EXPECT_EQ(unseen.triggers, kTriggerOutOfDistribution);
  EXPECT_GE(unseen.ood_feature, 0);
  // With the check off the same observation passes.
  p.out_of_distribution = false;
  EXPECT_EQ(Monitor(p, StraightAt10()).Assess(env.control_input(), {0.0, 0.0}, 1.0).triggers, 0u);
}

TEST(ShieldMonitor, OutOfDistributionByDistanceScore) {
  // Every feature inside its (generous) range, yet the observation as a
  // whole far from the training ones: only the distance score catches it.
  ObsStats s = StraightAt10();
  for (int i = 0; i < kObsSize; ++i) s.min[i] -= 100.0, s.max[i] += 100.0;
  ShieldParams p = HeldOverHorizon();
  p.out_of_distribution = true;
  p.ood_margin = 0.0;
  p.ood_distance = 1.0;
  PathFollowEnv env = MakeTestEnv();
  env.Reset(testpaths::Straight(200, 14.0));
  const ShieldAssessment a = Monitor(p, s).Assess(env.control_input(), {0.0, 0.0}, 1.0);
  EXPECT_EQ(a.ood_feature, -1);
  EXPECT_GT(a.ood_distance, s.distance_max);
  EXPECT_EQ(a.triggers, kTriggerOutOfDistribution);
}

TEST(ShieldParams, ControllersMustBeRegistered) {
  EXPECT_EQ(ShieldControllersRegistered(ShieldParams{}), "");
  for (const char* key : {"fallback", "predict_with"}) {
    Config cfg;
    (std::string(key) == "fallback" ? cfg.shield.fallback : cfg.shield.predict_with) = "autopilot";
    const std::string err = ShieldControllersRegistered(cfg.shield);
    EXPECT_NE(err.find(std::string("shield.") + key + " = \"autopilot\""), std::string::npos) << err;
    EXPECT_NE(cfg.Validate().find(std::string("shield.") + key), std::string::npos) << key;
    EXPECT_THROW(MakeShieldMonitor(cfg, std::nullopt), Error) << key;
  }
}

TEST(ShieldParams, ValidatesEveryKey) {
  EXPECT_EQ(ShieldParams{}.Validate(), "");
  auto check = [](auto edit, const char* key) {
    ShieldParams p;
    edit(p);
    EXPECT_NE(p.Validate().find(std::string("shield.") + key), std::string::npos) << key;
    EXPECT_THROW(Monitor(p), Error) << key;
  };
  check([](ShieldParams& p) { p.horizon = -1.0; }, "horizon");
  check([](ShieldParams& p) { p.hold_time = 2.0; }, "hold_time");
  check([](ShieldParams& p) { p.cte_envelope = 0.0; }, "cte_envelope");
  check([](ShieldParams& p) { p.heading_envelope_deg = std::nan(""); }, "heading_envelope_deg");
  check([](ShieldParams& p) { p.ood_margin = -0.1; }, "ood_margin");
  check([](ShieldParams& p) { p.ood_distance = 0.0; }, "ood_distance");
  check([](ShieldParams& p) { p.release_steps = 0; }, "release_steps");
  check([](ShieldParams& p) { p.release_fraction = 1.5; }, "release_fraction");
  check([](ShieldParams& p) { p.release_backoff = 0.5; }, "release_backoff");
}

// Drives `shield` over `path` and returns the supervision of every step.
std::vector<Supervision> DriveSupervised(ShieldController& shield, const Path& path) {
  PathFollowEnv env = MakeTestEnv();
  env.Reset(path);
  shield.Reset(env.control_input());
  std::vector<Supervision> steps;
  while (!env.done()) {
    env.Step(shield.Act(env.control_input()));
    steps.push_back(*shield.supervision());
  }
  return steps;
}

TEST(ShieldController, HandsBackOnlyAfterReleaseStepsCleanSteps) {
  // Full lock for steps 5..7, straight otherwise: one hand-over at step 5,
  // then the fallback drives until release_steps clean proposals in a row
  // with the car back inside the tightened envelopes.
  ShieldParams p = HeldOverHorizon();
  p.release_steps = 10;
  auto primary = std::make_unique<ScriptedController>(
      [](int k) { return k >= 5 && k <= 7 ? Action{1.0, 0.0} : Action{0.0, 0.0}; });
  ShieldController shield(std::move(primary), std::make_unique<StanleyController>(StanleyParams{}), Monitor(p));
  const std::vector<Supervision> steps = DriveSupervised(shield, testpaths::Straight(150, 10.0));
  int handovers = 0, first_fallback = -1, last_fallback = -1;
  for (int k = 0; k < static_cast<int>(steps.size()); ++k) {
    handovers += steps[k].handed_over;
    if (steps[k].fallback_acted) {
      if (first_fallback < 0) first_fallback = k;
      last_fallback = k;
    }
  }
  EXPECT_EQ(handovers, 1);
  EXPECT_EQ(first_fallback, 5);
  EXPECT_TRUE(steps[5].handed_over);
  EXPECT_EQ(steps[5].triggers & kTriggerPredictedCte, kTriggerPredictedCte);
  // Proposals are clean from step 8 on; the 10th clean one (step 17) is
  // the first the primary drives again.
  EXPECT_EQ(last_fallback, 16);
  for (int k = first_fallback; k <= last_fallback; ++k) EXPECT_TRUE(steps[k].fallback_acted) << k;
  for (int k = last_fallback + 1; k < static_cast<int>(steps.size()); ++k) EXPECT_FALSE(steps[k].fallback_acted) << k;
}

// The steps the fallback drives when the primary proposes full lock at steps
// 5..7 and again at 25..27 (straight otherwise), with release_steps = 10.
std::vector<int> FallbackStepsOfTwoFailures(double backoff) {
  ShieldParams p = HeldOverHorizon();
  p.release_steps = 10;
  p.release_backoff = backoff;
  auto primary = std::make_unique<ScriptedController>([](int k) {
    return (k >= 5 && k <= 7) || (k >= 25 && k <= 27) ? Action{1.0, 0.0} : Action{0.0, 0.0};
  });
  ShieldController shield(std::move(primary), std::make_unique<StanleyController>(StanleyParams{}), Monitor(p));
  const std::vector<Supervision> steps = DriveSupervised(shield, testpaths::Straight(200, 10.0));
  std::vector<int> fallback;
  for (int k = 0; k < static_cast<int>(steps.size()); ++k)
    if (steps[k].fallback_acted) fallback.push_back(k);
  return fallback;
}

TEST(ShieldController, EachHandOverDoublesTheCleanStepsTheNextReleaseNeeds) {
  // First failure: fallback for steps 5..16 (10 clean steps from 8 on), as
  // above. Second: from step 25, clean from 28; with the backoff of 2 the
  // release needs 20 clean steps (the fallback drives through step 46),
  // without backoff 10 (through step 36).
  std::vector<int> expected;
  for (int k = 5; k <= 16; ++k) expected.push_back(k);
  std::vector<int> once = expected, doubled = expected;
  for (int k = 25; k <= 36; ++k) once.push_back(k);
  for (int k = 25; k <= 46; ++k) doubled.push_back(k);
  EXPECT_EQ(FallbackStepsOfTwoFailures(1.0), once);
  EXPECT_EQ(FallbackStepsOfTwoFailures(2.0), doubled);
}

TEST(ShieldController, DoesNotChatterOnAFlickeringProposal) {
  // Every other proposal is full lock: without hysteresis control would
  // change hands every step; with it the fallback keeps driving.
  ShieldParams p = HeldOverHorizon();
  auto primary = std::make_unique<ScriptedController>(
      [](int k) { return k % 2 == 1 ? Action{1.0, 0.0} : Action{0.0, 0.0}; });
  ShieldController shield(std::move(primary), std::make_unique<StanleyController>(StanleyParams{}), Monitor(p));
  const std::vector<Supervision> steps = DriveSupervised(shield, testpaths::Straight(150, 10.0));
  int handovers = 0, fallback = 0;
  for (const Supervision& s : steps) handovers += s.handed_over, fallback += s.fallback_acted;
  EXPECT_EQ(handovers, 1);
  EXPECT_EQ(fallback, static_cast<int>(steps.size()) - 1);
}

TEST(ShieldController, ANeverTriggeredShieldChangesNothing) {
  // Stanley under the shield on a test track where its proposals never
  // trigger: every step and metric is Stanley's own.
  Config cfg;
  cfg.shield.out_of_distribution = false;
  PathFollowEnv env = MakeEnv(cfg);
  EvalParams one;
  one.tracks = 1;
  StanleyController alone(cfg.stanley);
  const EvalResult plain = EvaluateOnSeeds(alone, env, one, true);
  auto shield = MakeShielded(std::make_unique<StanleyController>(cfg.stanley), cfg, std::nullopt);
  const EvalResult shielded = EvaluateOnSeeds(*shield, env, one, true);
  EXPECT_EQ(shielded.controller, "stanley+shield");
  const SupervisionSummary sv = shielded.tracks[0].supervision;
  ASSERT_TRUE(sv.active);
  EXPECT_EQ(sv.primary, "stanley");
  EXPECT_EQ(sv.fallback, "mpc");
  EXPECT_EQ(sv.handovers, 0);
  EXPECT_EQ(sv.fallback_steps, 0);
  EXPECT_EQ(sv.steps, plain.tracks[0].metrics.steps);
  EXPECT_FALSE(plain.tracks[0].supervision.active);
  EXPECT_EQ(shielded.tracks[0].metrics.avg_cte, plain.tracks[0].metrics.avg_cte);
  EXPECT_EQ(shielded.tracks[0].metrics.max_abs_dv, plain.tracks[0].metrics.max_abs_dv);
  ASSERT_EQ(shielded.tracks[0].log.size(), plain.tracks[0].log.size());
  for (std::size_t k = 0; k < plain.tracks[0].log.size(); ++k) {
    EXPECT_EQ(shielded.tracks[0].log[k].x, plain.tracks[0].log[k].x) << k;
    EXPECT_EQ(shielded.tracks[0].log[k].actor, 0) << k;
    EXPECT_EQ(plain.tracks[0].log[k].actor, -1) << k;
  }
}

// A policy file with garbage weights (the shipped policy's tensors redrawn
// at random) under the shield with the Stanley fallback: the fallback drives
// nearly every step and every test track is completed; the results say who
// drove. (With the MPC fallback some slow tracks end stopped: the MPC, taking
// over a slow car at a large heading error, brakes it to a standstill;
// docs/safety.md.)
TEST(ShieldController, GarbageWeightsCompleteTheTestTracksWithTheFallbackDriving) {
  TensorFile f = LoadTensorFile(std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/policy.safetensors");
  Rng rng(5);
  for (nn::Tensor& t : f.tensors) {
    const bool variance = t.name.find("running_var") != std::string::npos;
    for (float& w : t.data) w = static_cast<float>(variance ? rng.Uniform(0.5, 2.0) : rng.Normal());
  }
  const std::string file = ::testing::TempDir() + "/shield_garbage_policy.safetensors";
  SaveTensorFile(f, file);
  Config cfg;
  cfg.shield.fallback = "stanley";
  auto shielded = MakeShieldedPolicy(file, cfg);
  PathFollowEnv env = MakeEnv(cfg);
  const EvalResult r = EvaluateOnSeeds(*shielded, env, cfg.eval, false);
  ASSERT_EQ(r.tracks.size(), 10u);
  for (const TrackResult& t : r.tracks) {
    EXPECT_EQ(t.metrics.end_reason, EndReason::kPathCompleted) << t.metrics.seed;
    EXPECT_GT(t.supervision.intervention_rate(), 0.9) << t.metrics.seed;
  }
}

}  // namespace
}  // namespace pf
