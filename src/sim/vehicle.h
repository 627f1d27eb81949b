// Kinematic bicycle model with actuator limits (docs/environment.md).
//
// The state is the rear-axle position, heading, speed and steering angle. A
// step takes a requested steering angle and acceleration, limits the steering
// rate and the acceleration, and integrates one explicit-Euler step of length
// dt. The same model drives the reference-path generator, the environment and
// the model-based controllers, so a reference path is always feasible.
#pragma once

#include <cmath>
#include <string>

#include "common/range_check.h"
#include "sim/dynamic_params.h"

namespace pf {

constexpr double kDegToRad = M_PI / 180.0;

struct VehicleParams {
  double dt = 0.1;                   // [s] control and integration step
  double wheelbase = 2.7;            // [m] rear axle to front axle
  double max_steer_deg = 30.0;       // [deg] steering limit; also the action scale
  double max_steer_rate_deg = 40.0;  // [deg/s] steering-rate limit (paper: delta-delta_max)
  double max_accel = 5.0;            // [m/s^2] acceleration limit; also the action scale
  // "kinematic" (the paper's bicycle above) or "dynamic" (single-track model
  // with tire forces, sim/dynamic_bicycle.h; docs/vehicle_dynamics.md). The
  // plant uses it; the controllers' own model stays the kinematic one.
  std::string model = "kinematic";
  DynamicVehicleParams dynamic;      // used by model = "dynamic"

  double max_steer() const { return max_steer_deg * kDegToRad; }
  double max_steer_rate() const { return max_steer_rate_deg * kDegToRad; }

  // Each field's range (its dynamic model's: DynamicVehicleParams::Ranges).
  static const RangeTable<VehicleParams>& Ranges();
  // The rules between fields, their ranges aside: with model "dynamic", the
  // dynamic model's (DynamicVehicleParams::CheckRules).
  std::string CheckRules() const;
  // Empty if valid (every range, the dynamic model's too, then the rules),
  // else "vehicle.<key> = <value>: <why>".
  std::string Validate() const;
};

struct VehicleState {
  double x = 0.0;      // [m] rear axle
  double y = 0.0;      // [m]
  double theta = 0.0;  // [rad] heading
  double v = 0.0;      // [m/s] speed
  double delta = 0.0;  // [rad] steering angle
};

// One model step from the requested steering angle [rad] and acceleration
// [m/s^2]. Requests outside the limits are clipped (docs/environment.md).
VehicleState StepVehicle(const VehicleParams& p, const VehicleState& s, double delta_req,
                         double a_req);

}  // namespace pf
