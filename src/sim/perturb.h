// How the simulated world differs from the paper's ideal one (docs/robustness.md):
// actuator dead time and lags, a steering misalignment, sensor noise and a
// plant that differs from the nominal model the controllers are given. All
// defaults are the paper's world; with them the environment's results are
// bit-identical to an environment without this layer.
#pragma once

#include <cstdint>
#include <string>

#include "common/range_check.h"

namespace pf {

struct PerturbParams {
  double action_delay = 0.0;     // [s] dead time, a multiple of vehicle.dt
  double steer_lag = 0.0;        // [s] first-order time constant of the steering angle
  double accel_lag = 0.0;        // [s] first-order time constant of the acceleration
  double steer_bias_deg = 0.0;   // [deg] road-wheel angle minus the reported angle
  double pose_noise = 0.0;       // [m] sigma of the estimated x and y
  double heading_noise = 0.0;    // [rad] sigma of the estimated heading
  double speed_noise = 0.0;      // [m/s] sigma of the estimated speed
  double wheelbase_scale = 1.0;  // true wheelbase / nominal
  double mass_scale = 1.0;       // true mass and yaw inertia / nominal (dynamic model)
  double friction = 1.0;         // road friction coefficient mu (dynamic model)
  std::uint64_t seed = 0;        // noise seed, mixed with the track seed

  // Dead time in whole steps of length dt (Validate checks it is whole).
  int DelaySteps(double dt) const;
  bool HasNoise() const { return pose_noise > 0.0 || heading_noise > 0.0 || speed_noise > 0.0; }
  // True when the actuators are not ideal (lags or a bias): the plant then
  // integrates its own actuator states instead of the paper's model step.
  bool HasActuatorDynamics() const { return steer_lag > 0.0 || accel_lag > 0.0 || steer_bias_deg != 0.0; }

  // Each field's range ("perturb.<key>").
  static const RangeTable<PerturbParams>& Ranges();
  // The rules between fields, their ranges aside: the dead time in whole
  // steps of dt.
  std::string CheckRules(double dt) const;
  // Empty if valid (the ranges, then the rules), else
  // "perturb.<key> = <value>: <why>".
  std::string Validate(double dt) const;
};

// "" if `seconds` is a whole multiple of dt, else
// "NAME = seconds: must be a whole multiple of vehicle.dt".
std::string CheckWholeSteps(const std::string& name, double seconds, double dt);

}  // namespace pf
