// How the simulated world differs from the paper's ideal one (docs/robustness.md):
// actuator dead time and lags, a steering misalignment, sensor noise and a
// plant that differs from the nominal model the controllers are given. All
// defaults are the paper's world; with them the environment's results are
// bit-identical to an environment without this layer.
#pragma once

#include <cstdint>
#include <string>

namespace pf {

struct PerturbParams {
  double action_delay = 0.0;     // [s] dead time, a multiple of vehicle.dt, in [0, 1]
  double steer_lag = 0.0;        // [s] first-order time constant of the steering angle, in [0, 5]
  double accel_lag = 0.0;        // [s] first-order time constant of the acceleration, in [0, 5]
  double steer_bias_deg = 0.0;   // [deg] road-wheel angle minus the reported angle, in [-10, 10]
  double pose_noise = 0.0;       // [m] sigma of the estimated x and y, in [0, 5]
  double heading_noise = 0.0;    // [rad] sigma of the estimated heading, in [0, 0.5]
  double speed_noise = 0.0;      // [m/s] sigma of the estimated speed, in [0, 5]
  double wheelbase_scale = 1.0;  // true wheelbase / nominal, in [0.5, 2]
  double mass_scale = 1.0;       // true mass and yaw inertia / nominal (dynamic model), in [0.5, 3]
  double friction = 1.0;         // road friction coefficient mu (dynamic model), in [0.1, 1.5]
  std::uint64_t seed = 0;        // noise seed, mixed with the track seed

  // Dead time in whole steps of length dt (Validate checks it is whole).
  int DelaySteps(double dt) const;
  bool HasNoise() const { return pose_noise > 0.0 || heading_noise > 0.0 || speed_noise > 0.0; }
  // True when the actuators are not ideal (lags or a bias): the plant then
  // integrates its own actuator states instead of the paper's model step.
  bool HasActuatorDynamics() const { return steer_lag > 0.0 || accel_lag > 0.0 || steer_bias_deg != 0.0; }

  // Empty if valid, else "perturb.<key> = <value>: <why>".
  std::string Validate(double dt) const;
};

}  // namespace pf
