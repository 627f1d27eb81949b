#include "sim/vehicle.h"

#include <cmath>

#include <gtest/gtest.h>

namespace pf {
namespace {

TEST(Vehicle, StraightLineStepByHand) {
  VehicleParams p;
  VehicleState s;
  s.v = 10.0;
  const VehicleState n = StepVehicle(p, s, 0.0, 2.0);
  EXPECT_DOUBLE_EQ(n.x, 1.0);   // 10 m/s * 0.1 s
  EXPECT_DOUBLE_EQ(n.y, 0.0);
  EXPECT_DOUBLE_EQ(n.theta, 0.0);
  EXPECT_DOUBLE_EQ(n.v, 10.2);  // + 2 m/s^2 * 0.1 s
  EXPECT_DOUBLE_EQ(n.delta, 0.0);
}

TEST(Vehicle, HeadingUsesSteeringBeforeTheStep) {
  VehicleParams p;
  VehicleState s;
  s.v = 5.0;
  s.theta = 0.5;
  s.delta = 0.2;
  const VehicleState n = StepVehicle(p, s, 0.2, 0.0);
  EXPECT_DOUBLE_EQ(n.x, 5.0 * std::cos(0.5) * 0.1);
  EXPECT_DOUBLE_EQ(n.y, 5.0 * std::sin(0.5) * 0.1);
  EXPECT_DOUBLE_EQ(n.theta, 0.5 + 5.0 * std::tan(0.2) / 2.7 * 0.1);
  EXPECT_DOUBLE_EQ(n.delta, 0.2);
}

TEST(Vehicle, SteeringRateIsLimited) {
  VehicleParams p;  // 40 deg/s, dt 0.1 => at most 4 deg per step
  VehicleState s;
  s.v = 1.0;
  VehicleState n = StepVehicle(p, s, 30.0 * kDegToRad, 0.0);
  EXPECT_NEAR(n.delta, 4.0 * kDegToRad, 1e-15);
  n = StepVehicle(p, n, -30.0 * kDegToRad, 0.0);
  EXPECT_NEAR(n.delta, 0.0, 1e-15);
  // A small request is reached exactly.
  n = StepVehicle(p, n, 1.0 * kDegToRad, 0.0);
  EXPECT_NEAR(n.delta, 1.0 * kDegToRad, 1e-15);
}

TEST(Vehicle, SteeringAngleIsClippedAtMaxSteer) {
  VehicleParams p;
  p.max_steer_rate_deg = 1000.0;  // fast enough to hit the limit in one step
  VehicleState s;
  const VehicleState n = StepVehicle(p, s, 80.0 * kDegToRad, 0.0);
  EXPECT_NEAR(n.delta, 30.0 * kDegToRad, 1e-15);
}

TEST(Vehicle, AccelerationIsClipped) {
  VehicleParams p;
  VehicleState s;
  s.v = 10.0;
  EXPECT_DOUBLE_EQ(StepVehicle(p, s, 0.0, 50.0).v, 10.5);
  EXPECT_DOUBLE_EQ(StepVehicle(p, s, 0.0, -50.0).v, 9.5);
}

TEST(Vehicle, ValidationNamesTheField) {
  VehicleParams p;
  EXPECT_EQ(p.Validate(), "");
  p.dt = 0.0;
  EXPECT_NE(p.Validate().find("vehicle.dt"), std::string::npos);
  p = VehicleParams{};
  p.max_steer_deg = 95;
  EXPECT_NE(p.Validate().find("vehicle.max_steer_deg"), std::string::npos);
  p = VehicleParams{};
  p.max_accel = std::nan("");
  EXPECT_NE(p.Validate().find("vehicle.max_accel"), std::string::npos);
}

}  // namespace
}  // namespace pf
