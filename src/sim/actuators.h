// The actuators between a controller's command and the car
// (docs/robustness.md): a dead time (a ring buffer of whole steps), the
// steering-rate and steering limits, first-order lags of the steering angle
// and of the acceleration behind their commands, and a constant misalignment
// of the road wheels. With no lags and no bias the plant keeps the paper's
// model step (sim/vehicle.h), so the ideal actuators cost nothing.
#pragma once

#include <array>
#include <vector>

#include "sim/perturb.h"
#include "sim/vehicle.h"

namespace pf {

// The per-step factor of a first-order lag with time constant tau [s], exact
// for a command held over the step: y += (u - y) * (1 - exp(-dt / tau)); 1
// for tau = 0 (no lag). The MPC's lag model uses the same.
double LagAlpha(double dt, double tau);

// A normalised command [steer, accel] in [-1, 1]^2.
using Command = std::array<double, 2>;

// Dead time of a whole number of steps: Push returns the command pushed that
// many calls before (zeros during the first calls: no steering change from
// the initial straight wheels, no acceleration).
class DeadTime {
 public:
  void Configure(int steps);  // allocates; not for the hot loop
  void Reset();
  Command Push(const Command& computed);
  int steps() const { return steps_; }

 private:
  int steps_ = 0;
  std::vector<Command> ring_;
  std::size_t head_ = 0;
};

// Steering and drive behind a rate-limited command.
class ActuatorDynamics {
 public:
  void Configure(const VehicleParams& vehicle, const PerturbParams& p);
  void Reset(double initial_delta);

  // The road-wheel angle and acceleration that act during this step
  // (explicit Euler: the steering angle at the start of the step) and the
  // steering angle after it, from the requested angle [rad] and
  // acceleration [m/s^2] and the car's steering angle at the start.
  struct Output {
    double road_wheel = 0.0;  // [rad] the reported angle plus the misalignment
    double accel = 0.0;       // [m/s^2]
    double next_delta = 0.0;  // [rad] the reported angle after the step
  };
  Output Step(double delta_req, double a_req, double delta_now);

  double steer_command() const { return steer_command_; }

 private:
  VehicleParams vehicle_;
  double steer_alpha_ = 1.0, accel_alpha_ = 1.0;  // 1 - exp(-dt / T), 1 without lag
  double bias_ = 0.0;
  double steer_command_ = 0.0;  // [rad] after the rate and angle limits
  double accel_ = 0.0;          // [m/s^2] the lagged acceleration
};

}  // namespace pf
