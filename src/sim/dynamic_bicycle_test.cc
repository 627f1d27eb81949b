#include "sim/dynamic_bicycle.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

namespace pf {
namespace {

constexpr double kWheelbase = 2.7;
constexpr double kDt = 0.1;

double UndersteerGradient(const DynamicVehicleParams& p) {
  const double lf = p.cg_to_front, lr = kWheelbase - lf;
  return p.mass / kWheelbase * (lr / p.cornering_stiffness_front - lf / p.cornering_stiffness_rear);
}

// CG position of a rear-axle state.
void CgPosition(const DynamicVehicleParams& p, const VehicleState& s, double* x, double* y) {
  const double lr = kWheelbase - p.cg_to_front;
  *x = s.x + lr * std::cos(s.theta);
  *y = s.y + lr * std::sin(s.theta);
}

TEST(DynamicBicycle, DefaultsAreValidAndUndersteer) {
  const DynamicVehicleParams p;
  EXPECT_EQ(p.Validate(), "");
  EXPECT_EQ(p.Validate(kWheelbase), "");
  EXPECT_GT(UndersteerGradient(p), 0.0);
}

TEST(DynamicBicycle, BrushTireIsLinearAtSmallSlipAndSaturates) {
  const double c = 1e5, fmax = 8000.0;
  double slope = 0.0;
  EXPECT_NEAR(BrushTireForce(c, fmax, 1e-5, &slope), c * 1e-5, 1e-3);
  EXPECT_NEAR(slope, c, 1e2);
  const double z_slide = 3.0 * fmax / c;
  EXPECT_DOUBLE_EQ(BrushTireForce(c, fmax, z_slide, &slope), fmax);
  EXPECT_EQ(slope, 0.0);
  EXPECT_DOUBLE_EQ(BrushTireForce(c, fmax, -10.0), -fmax);
  EXPECT_EQ(BrushTireForce(c, 0.0, 0.1), 0.0);
  // Continuous at full sliding, monotone before it.
  EXPECT_NEAR(BrushTireForce(c, fmax, z_slide * (1 - 1e-9)), fmax, 1e-3);
  double prev = 0.0;
  for (double z = 0.0; z < 1.5 * z_slide; z += z_slide / 100) {
    const double f = BrushTireForce(c, fmax, z);
    EXPECT_GE(f, prev);
    EXPECT_LE(f, fmax);
    prev = f;
  }
}

TEST(DynamicBicycle, SteadyStateSteeringMatchesUndersteerGradient) {
  // 10 m/s on a 100 m circle: a_y = 1 m/s^2, a tenth of the friction limit.
  const DynamicVehicleParams p;
  const double v = 10.0, radius = 100.0, mu = 1.0;
  const double k_us = UndersteerGradient(p);
  const double steer = kWheelbase / radius + k_us * v * v / radius;
  VehicleState s;
  s.v = v;
  s.delta = steer;
  DynamicState d;
  for (int k = 0; k < 300; ++k) StepDynamicBicycle(p, kWheelbase, mu, kDt, steer, 0.0, &s, &d);
  // Steady: the state no longer changes.
  DynamicState before = d;
  StepDynamicBicycle(p, kWheelbase, mu, kDt, steer, 0.0, &s, &d);
  EXPECT_NEAR(d.yaw_rate, before.yaw_rate, 1e-9);
  EXPECT_NEAR(d.v_lat, before.v_lat, 1e-9);
  // The CG circles at speed |(v, v_lat)| with the yaw rate.
  const double speed = std::hypot(v, d.v_lat);
  const double r_meas = speed / d.yaw_rate;
  const double ay_meas = speed * d.yaw_rate;
  const double steer_linear = kWheelbase / r_meas + k_us * ay_meas;
  EXPECT_NEAR(r_meas, radius, 0.01 * radius);
  EXPECT_NEAR(steer, steer_linear, 0.01 * steer);
  // The understeer part itself, within the brush tire's small nonlinearity.
  EXPECT_NEAR(steer - kWheelbase / r_meas, k_us * ay_meas, 0.05 * k_us * ay_meas);
  EXPECT_NEAR(LateralAcceleration(p, kWheelbase, mu, steer, 0.0, s, d), ay_meas, 1e-3);
}

TEST(DynamicBicycle, StableAndAccurateAtHighwaySpeed) {
  // A small steering step at 25 m/s: the yaw rate settles at the linear
  // steady state r = v delta / (L + K_us v^2), and the transient with the
  // 0.1 s step (five sub-steps) follows a 100x finer integration.
  const DynamicVehicleParams p;
  const double v = 25.0, steer = 0.004;  // a_y = 0.64 m/s^2: the tires are linear
  auto run = [&](double dt, double duration) {
    VehicleState s;
    s.v = v;
    DynamicState d;
    const int n = static_cast<int>(std::round(duration / dt));
    for (int k = 0; k < n; ++k) StepDynamicBicycle(p, kWheelbase, 1.0, dt, steer, 0.0, &s, &d);
    return d;
  };
  const double r_steady = v * steer / (kWheelbase + UndersteerGradient(p) * v * v);
  EXPECT_NEAR(run(kDt, 20.0).yaw_rate, r_steady, 0.01 * r_steady);
  for (double t : {0.2, 0.5, 1.0}) {
    const DynamicState coarse = run(kDt, t), fine = run(kDt / 100, t);
    EXPECT_NEAR(coarse.yaw_rate, fine.yaw_rate, 0.005 * r_steady) << t;
    EXPECT_NEAR(coarse.v_lat, fine.v_lat, 1e-4) << t;
  }
}

// Drives both models with the same steering requests through the same
// actuator model (StepVehicle's rate and angle limits).
TEST(DynamicBicycle, LowSpeedTrajectoryMatchesKinematicModel) {
  const DynamicVehicleParams p;
  const VehicleParams vp;
  VehicleState kin;
  kin.v = 1.0;
  VehicleState dyn = kin;
  DynamicState d;
  for (int k = 0; k < 300; ++k) {
    const double delta_req = 0.5 * std::sin(0.05 * k);
    const double a_req = 0.05 * std::sin(0.1 * k);
    const VehicleState next_kin = StepVehicle(vp, kin, delta_req, a_req);
    const double steer = dyn.delta;  // StepVehicle steers with the angle before the step
    StepDynamicBicycle(p, kWheelbase, 1.0, kDt, steer, std::clamp(a_req, -vp.max_accel, vp.max_accel), &dyn, &d);
    dyn.delta = next_kin.delta;  // the actuator model owns delta
    kin = next_kin;
    ASSERT_NEAR(dyn.x, kin.x, 1e-9) << k;
    ASSERT_NEAR(dyn.y, kin.y, 1e-9) << k;
    ASSERT_NEAR(dyn.theta, kin.theta, 1e-9) << k;
    ASSERT_NEAR(dyn.v, kin.v, 1e-12) << k;
    ASSERT_NEAR(d.yaw_rate, kin.v * std::tan(steer) / kWheelbase, 1e-12) << k;
  }
}

TEST(DynamicBicycle, BlendZoneStaysCloseToKinematicModel) {
  // At 2.5 m/s (inside the blend) the tires barely slip: over 50 m of slalom
  // the trajectories stay within 0.15 m (0.3 % of the distance; the kinematic
  // model's single Euler step per 0.1 s accounts for part of it).
  const DynamicVehicleParams p;
  const VehicleParams vp;
  VehicleState kin;
  kin.v = 2.5;
  VehicleState dyn = kin;
  DynamicState d = KinematicDynamicState(p, kWheelbase, 1.0, 0.0, kin.v);
  double max_err = 0.0;
  for (int k = 0; k < 200; ++k) {
    const VehicleState next_kin = StepVehicle(vp, kin, 0.4 * std::sin(0.1 * k), 0.0);
    StepDynamicBicycle(p, kWheelbase, 1.0, kDt, dyn.delta, 0.0, &dyn, &d);
    dyn.delta = next_kin.delta;
    kin = next_kin;
    max_err = std::max(max_err, std::hypot(dyn.x - kin.x, dyn.y - kin.y));
  }
  EXPECT_LT(max_err, 0.15);
  EXPECT_GT(max_err, 1e-4);  // the dynamic model did take part
}

TEST(DynamicBicycle, StepIsContinuousAcrossTheBlendSpeeds) {
  const DynamicVehicleParams p;
  for (double v_edge : {p.blend_speed_low, p.blend_speed_high}) {
    VehicleState s[2];
    DynamicState d[2];
    for (int i = 0; i < 2; ++i) {
      s[i].v = v_edge + (i == 0 ? -1e-9 : 1e-9);
      d[i] = KinematicDynamicState(p, kWheelbase, 1.0, 0.2, s[i].v);
      d[i].yaw_rate *= 0.9;  // not the kinematic state, so both models matter
      StepDynamicBicycle(p, kWheelbase, 1.0, kDt, 0.3, 1.0, &s[i], &d[i]);
    }
    EXPECT_NEAR(s[0].x, s[1].x, 1e-7) << v_edge;
    EXPECT_NEAR(s[0].y, s[1].y, 1e-7) << v_edge;
    EXPECT_NEAR(s[0].theta, s[1].theta, 1e-7) << v_edge;
    EXPECT_NEAR(d[0].yaw_rate, d[1].yaw_rate, 1e-6) << v_edge;
    EXPECT_NEAR(d[0].v_lat, d[1].v_lat, 1e-6) << v_edge;
  }
}

// Aggressive steering at speed: full-lock steps and a fast slalom, with and
// without braking. The lateral acceleration of the CG, both as the model
// reports it and as the second difference of the CG's world positions,
// stays within mu * g.
void ExpectLateralAccelerationWithinFriction(double mu, double v0, double accel) {
  const DynamicVehicleParams p;
  const double limit = mu * kGravity;
  const double steer_max = 30.0 * kDegToRad;
  VehicleState s;
  s.v = v0;
  DynamicState d;
  double px[3], py[3], heading[3];
  double max_model = 0.0, max_measured = 0.0;
  for (int k = 0; k < 400 && s.v > p.blend_speed_high; ++k) {
    const double steer = k < 100 ? steer_max * (k % 20 < 10 ? 1 : -1)   // bang-bang
                                 : steer_max * std::sin(0.8 * k);        // slalom
    max_model = std::max(max_model, std::abs(LateralAcceleration(p, kWheelbase, mu, steer, accel, s, d)));
    StepDynamicBicycle(p, kWheelbase, mu, kDt, steer, accel, &s, &d);
    ASSERT_TRUE(std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(d.yaw_rate));
    CgPosition(p, s, &px[k % 3], &py[k % 3]);
    heading[k % 3] = s.theta;
    if (k >= 2) {
      const int a = (k - 2) % 3, b = (k - 1) % 3, c = k % 3;
      const double ax = (px[c] - 2 * px[b] + px[a]) / (kDt * kDt);
      const double ay = (py[c] - 2 * py[b] + py[a]) / (kDt * kDt);
      const double lateral = -std::sin(heading[b]) * ax + std::cos(heading[b]) * ay;
      max_measured = std::max(max_measured, std::abs(lateral));
    }
  }
  EXPECT_LE(max_model, limit + 1e-9);
  EXPECT_GT(max_model, 0.8 * limit * std::sqrt(std::max(0.0, 1 - std::pow(accel / limit, 2))));  // it did reach the limit
  // The second difference over 0.2 s of a spinning car adds some error.
  EXPECT_LE(max_measured, 1.1 * limit) << "mu " << mu;
}

TEST(DynamicBicycle, LateralAccelerationWithinFrictionMu10) { ExpectLateralAccelerationWithinFriction(1.0, 20.0, 0.0); }
TEST(DynamicBicycle, LateralAccelerationWithinFrictionMu06) { ExpectLateralAccelerationWithinFriction(0.6, 20.0, 0.0); }
TEST(DynamicBicycle, LateralAccelerationWithinFrictionWhileBraking) {
  ExpectLateralAccelerationWithinFriction(1.0, 25.0, -4.0);
  ExpectLateralAccelerationWithinFriction(0.6, 25.0, -3.0);
}

TEST(DynamicBicycle, AccelerationIsLimitedByFriction) {
  const DynamicVehicleParams p;
  VehicleState s;
  s.v = 10.0;
  DynamicState d;
  StepDynamicBicycle(p, kWheelbase, 0.3, kDt, 0.0, -5.0, &s, &d);
  EXPECT_NEAR(s.v, 10.0 - 0.3 * kGravity * kDt, 1e-9);
}

TEST(DynamicBicycle, SpeedNeverGoesNegative) {
  const DynamicVehicleParams p;
  for (double v0 : {0.2, 2.0, 4.0}) {
    VehicleState s;
    s.v = v0;
    DynamicState d;
    for (int k = 0; k < 20; ++k) {
      StepDynamicBicycle(p, kWheelbase, 1.0, kDt, 0.3, -5.0, &s, &d);
      ASSERT_GE(s.v, 0.0);
    }
    EXPECT_EQ(s.v, 0.0);
    EXPECT_EQ(d.yaw_rate, 0.0);
  }
}

TEST(DynamicBicycle, StepIsFiniteForAllInputsInRange) {
  const DynamicVehicleParams p;
  std::mt19937_64 rng(7);
  auto u = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  for (int trial = 0; trial < 20000; ++trial) {
    VehicleState s;
    s.theta = u(-10, 10);
    s.v = trial % 10 == 0 ? 0.0 : u(0, 40);
    DynamicState d;
    d.v_lat = u(-15, 15);
    d.yaw_rate = u(-4, 4);
    const double mu = u(0.01, 2.0), steer = u(-0.7, 0.7), accel = u(-10, 10);
    const double dt = trial % 3 == 0 ? 1.0 : u(0.001, 0.2);
    const double ay = LateralAcceleration(p, kWheelbase, mu, steer, accel, s, d);
    ASSERT_TRUE(std::isfinite(ay));
    ASSERT_LE(std::abs(ay), mu * kGravity + 1e-9);
    StepDynamicBicycle(p, kWheelbase, mu, dt, steer, accel, &s, &d);
    ASSERT_TRUE(std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.theta) && std::isfinite(s.v) &&
                std::isfinite(d.v_lat) && std::isfinite(d.yaw_rate))
        << trial;
    ASSERT_GE(s.v, 0.0);
  }
}

TEST(DynamicBicycle, ValidateRejectsBadValues) {
  auto expect_bad = [](DynamicVehicleParams p, const char* key) {
    const std::string err = p.Validate(kWheelbase);
    EXPECT_EQ(err.rfind(std::string("vehicle.") + key + " = ", 0), 0u) << err;
    EXPECT_NE(err.find(": must be "), std::string::npos) << err;
  };
  DynamicVehicleParams p;
  p.mass = 10.0;                              expect_bad(p, "mass");
  p = {}; p.mass = std::nan("");              expect_bad(p, "mass");
  p = {}; p.yaw_inertia = 0.0;                expect_bad(p, "yaw_inertia");
  p = {}; p.cg_to_front = 0.0;                expect_bad(p, "cg_to_front");
  p = {}; p.cg_to_front = kWheelbase;         expect_bad(p, "cg_to_front");
  p = {}; p.cornering_stiffness_front = -1.0; expect_bad(p, "cornering_stiffness_front");
  p = {}; p.cornering_stiffness_rear = 1e9;   expect_bad(p, "cornering_stiffness_rear");
  p = {}; p.blend_speed_low = 0.0;            expect_bad(p, "blend_speed_low");
  p = {}; p.blend_speed_high = p.blend_speed_low; expect_bad(p, "blend_speed_high");
  p = {}; p.blend_speed_high = INFINITY;      expect_bad(p, "blend_speed_high");
  p = {}; p.cg_to_front = kWheelbase;
  EXPECT_EQ(p.Validate(), "");  // only the wheelbase overload knows the wheelbase
}

// Not a pass/fail test: prints the throughput of the step at highway speed
// (the dynamic model with all sub-steps, the expensive case).
TEST(DynamicBicycle, Throughput) {
  const DynamicVehicleParams p;
  VehicleState s;
  s.v = 20.0;
  DynamicState d;
  const int n = 2'000'000;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  for (int k = 0; k < n; ++k) {
    const double steer = 0.05 * ((k >> 4) & 1 ? 1.0 : -1.0);
    StepDynamicBicycle(p, kWheelbase, 1.0, kDt, steer, 0.0, &s, &d);
  }
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // CPU time is less sensitive than wall time to other work on the machine.
  const double cpu_sec = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  ASSERT_TRUE(std::isfinite(s.x));
  std::printf("[ INFO     ] StepDynamicBicycle at 20 m/s: %.2f M steps/s wall, %.2f M steps/s CPU\n",
              n / sec * 1e-6, n / cpu_sec * 1e-6);
  RecordProperty("steps_per_second", static_cast<int>(n / sec));
}

}  // namespace
}  // namespace pf
