// The MPC's Kalman filter (control/state_filter.h, mpc.estimator =
// "kalman"): exact where the sensors are, a wheelbase it finds, a pose far
// less noisy than the sensors', and the "realistic" goal it was built for.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "agent/residual.h"
#include "common/error.h"
#include "common/rng.h"
#include "config/config.h"
#include "control/mpc.h"
#include "control/mpc_kinematic_lag.h"
#include "control/state_filter.h"
#include "eval/evaluate.h"

namespace pf {
namespace {

Config With(std::initializer_list<const char*> overrides) {
  Config cfg;
  for (const char* o : overrides) ApplyOverride(o, &cfg);
  EXPECT_EQ(cfg.Validate(), "");
  return cfg;
}

// The "realistic" condition, the MPC told its dead time and steering lag.
Config Realistic() {
  return With({"perturb.action_delay=0.1", "perturb.pose_noise=0.1", "perturb.heading_noise=0.01",
               "perturb.steer_lag=0.1", "perturb.wheelbase_scale=1.1", "mpc.delay_compensation=0.1",
               "mpc.steer_lag=0.1"});
}

// Without noise and with the true car told, the filter's prediction is
// the measurement: the episode is the one planned from the estimate as it is.
TEST(MpcFilter, WithoutNoiseDrivesAsTheMeasuredEstimate) {
  Config cfg = With({"perturb.action_delay=0.2", "perturb.steer_lag=0.27", "perturb.accel_lag=0.1",
                     "mpc.delay_compensation=0.2", "mpc.steer_lag=0.27", "mpc.accel_lag=0.1",
                     "mpc.kalman_wheelbase_sigma=0", "mpc.kalman_steer_bias_sigma=0"});
  cfg.eval.first_seed += 3;
  PathFollowEnv measured_env = MakeEnv(cfg), kalman_env = MakeEnv(cfg);
  MpcController measured(cfg.mpc);
  cfg.mpc.estimator = "kalman";
  MpcController kalman(cfg.mpc);
  measured_env.Reset(cfg.eval.first_seed);
  kalman_env.Reset(cfg.eval.first_seed);
  measured.Reset(measured_env.control_input());
  kalman.Reset(kalman_env.control_input());
  double worst = 0.0;
  int steps = 0;
  for (; steps < 300 && !measured_env.done() && !kalman_env.done(); ++steps) {
    measured_env.Step(measured.Act(measured_env.control_input()));
    kalman_env.Step(kalman.Act(kalman_env.control_input()));
    worst = std::max({worst, std::abs(measured_env.state().x - kalman_env.state().x),
                      std::abs(measured_env.state().y - kalman_env.state().y)});
  }
  EXPECT_EQ(steps, 300);
  EXPECT_LT(worst, 1e-6) << "over " << steps << " steps";
}

// The filter on its own: a car with a 10 % longer wheelbase than the
// model's and road wheels misaligned by 1 deg, steered by a sine, measured
// with the sensors of "realistic". The wheelbase is found within 1 %, the
// misalignment within 0.1 deg, and the filtered pose is several times
// closer to the truth than the measurements.
TEST(MpcFilter, FindsTheWheelbaseAndMisalignmentAndFiltersThePose) {
  VehicleParams nominal;
  VehicleParams longer = nominal;
  longer.wheelbase *= 1.1;
  KinematicLagModel truth(longer, 0.1, 0.0);
  const double bias = 1.0 * kDegToRad;
  truth.SetSteerBias(bias);
  KinematicLagModel model(nominal, 0.1, 0.0);
  KalmanParams k;  // the defaults: pose 0.1 m, heading 0.01 rad
  StateFilter<KinematicLagModel> filter(k);
  KinematicLagModel::State x;
  x << 0.0, 0.0, 0.0, 15.0, 0.0, 0.0, 0.0;
  filter.Reset(x, nominal.wheelbase);
  Rng rng(7);
  double sq_measured = 0.0, sq_filtered = 0.0;
  int counted = 0;
  Action command{0.0, 0.0};
  for (int step = 0; step < 1200; ++step) {
    if (step > 0) {
      filter.Predict(&model, command);
      x = truth.Apply(x, command);
    }
    VehicleState est = truth.Vehicle(x);
    est.x += 0.1 * rng.Normal();
    est.y += 0.1 * rng.Normal();
    est.theta += 0.01 * rng.Normal();
    const KinematicLagModel::State z = filter.Correct(est);
    if (step >= 600) {
      sq_measured += std::pow(est.x - x[0], 2) + std::pow(est.y - x[1], 2);
      sq_filtered += std::pow(z[0] - x[0], 2) + std::pow(z[1] - x[1], 2);
      ++counted;
    }
    command = Action{0.3 * std::sin(0.02 * step), 0.0};
  }
  EXPECT_NEAR(filter.wheelbase(), longer.wheelbase, 0.01 * longer.wheelbase);
  EXPECT_NEAR(filter.steer_bias(), bias, 0.1 * kDegToRad);
  const double rms_measured = std::sqrt(sq_measured / counted), rms_filtered = std::sqrt(sq_filtered / counted);
  EXPECT_NEAR(rms_measured, 0.1 * std::sqrt(2.0), 0.02);
  EXPECT_LT(rms_filtered, rms_measured / 3.0) << rms_filtered << " m against " << rms_measured << " m";
}

// A car far from the model (three times the wheelbase, 8 deg of
// misalignment): the estimates stop at twice the nominal wheelbase and
// 0.1 rad, and the filtered state stays finite.
TEST(MpcFilter, KeepsItsEstimatesPlausible) {
  VehicleParams nominal;
  VehicleParams odd = nominal;
  odd.wheelbase *= 3.0;
  KinematicLagModel truth(odd, 0.1, 0.0);
  truth.SetSteerBias(8.0 * kDegToRad);
  KinematicLagModel model(nominal, 0.1, 0.0);
  KalmanParams k;
  k.wheelbase_sigma = 3.0;
  k.steer_bias_sigma = 0.2;
  StateFilter<KinematicLagModel> filter(k);
  KinematicLagModel::State x;
  x << 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0;
  filter.Reset(x, nominal.wheelbase);
  Action command{0.0, 0.0};
  for (int step = 0; step < 600; ++step) {
    if (step > 0) {
      filter.Predict(&model, command);
      x = truth.Apply(x, command);
    }
    const KinematicLagModel::State z = filter.Correct(truth.Vehicle(x));
    ASSERT_TRUE(z.allFinite()) << "step " << step;
    EXPECT_GE(filter.wheelbase(), 0.5 * nominal.wheelbase);
    EXPECT_LE(filter.wheelbase(), 2.0 * nominal.wheelbase);
    EXPECT_LE(std::abs(filter.steer_bias()), 0.1);
    command = Action{0.5 * std::sin(0.03 * step), 0.0};
  }
  EXPECT_EQ(filter.wheelbase(), 2.0 * nominal.wheelbase);
}

// The goal of the told MPC under "realistic" (docs/controllers.md: 10/10 at
// 0.035 m on the test tracks): on two test tracks, every track completed
// and avg cte <= 0.1 m with the filter, where the measured estimate is
// farther off.
TEST(MpcFilter, RealisticWithinATenthOfAMetre) {
  Config cfg = Realistic();
  cfg.eval.tracks = 2;
  PathFollowEnv env = MakeEnv(cfg);
  MpcController measured(cfg.mpc);
  const EvalResult m = EvaluateOnSeeds(measured, env, cfg.eval, false);
  cfg.mpc.estimator = "kalman";
  MpcController kalman(cfg.mpc);
  const EvalResult k = EvaluateOnSeeds(kalman, env, cfg.eval, false);
  EXPECT_EQ(CompletedTracks(k), 2);
  EXPECT_LE(k.average.avg_cte, 0.1);
  EXPECT_LT(k.average.avg_cte, 0.5 * m.average.avg_cte) << k.average.avg_cte << " m against " << m.average.avg_cte;
}

TEST(MpcFilter, SettingsAreChecked) {
  MpcParams p;
  p.estimator = "ekf";
  EXPECT_EQ(p.Validate(), "mpc.estimator = \"ekf\": must be \"measured\" or \"kalman\"");
  p = MpcParams{};
  p.estimator = "kalman";
  p.estimate_gain = 0.5;
  EXPECT_NE(p.Validate().find("mpc.estimate_gain = 0.5: the constant-gain observer is for mpc.estimator = "
                              "\"measured\""),
            std::string::npos)
      << p.Validate();
  p = MpcParams{};
  p.kalman.pose_sigma = 0.0;
  EXPECT_EQ(p.Validate(), "mpc.kalman_pose_sigma = 0: must be in (0, 10] m");
  Config cfg;
  ApplyOverride("mpc.kalman_heading_drift=-1", &cfg);
  EXPECT_EQ(cfg.Validate(), "mpc.kalman_heading_drift = -1: must be in [0, 1] rad");
}

// Policy files keep their base MPC's settings: the filter's are written,
// and a file written before the filter (none of its keys) loads with the
// filter off; some of its keys without the rest is an error.
TEST(MpcFilter, PolicyFilesKeepTheFilterSettings) {
  MpcParams p;
  p.estimator = "kalman";
  p.kalman.pose_sigma = 0.2;
  const nlohmann::json j = MpcToJson(p);
  const MpcParams back = MpcFromJson(j, "f");
  EXPECT_EQ(back.estimator, "kalman");
  EXPECT_EQ(back.kalman.pose_sigma, 0.2);

  nlohmann::json old = j;
  for (const char* key : {"estimator", "kalman_pose_sigma", "kalman_heading_sigma", "kalman_speed_sigma",
                          "kalman_pose_drift", "kalman_heading_drift", "kalman_speed_drift",
                          "kalman_wheelbase_sigma", "kalman_wheelbase_drift",
                          "kalman_steer_bias_sigma", "kalman_steer_bias_drift"})
    old.erase(key);
  const MpcParams legacy = MpcFromJson(old, "f");
  EXPECT_EQ(legacy.estimator, "measured");
  EXPECT_EQ(legacy.kalman.pose_sigma, KalmanParams{}.pose_sigma);

  nlohmann::json partial = j;
  partial.erase("kalman_speed_drift");
  try {
    MpcFromJson(partial, "f");
    ADD_FAILURE() << "a partial filter loaded";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "f: 'kalman_speed_drift' is missing");
  }
}

}  // namespace
}  // namespace pf
