#include "sim/actuators.h"

#include <algorithm>
#include <cmath>

namespace pf {

void DeadTime::Configure(int steps) {
  steps_ = steps;
  ring_.assign(static_cast<std::size_t>(steps), Command{0.0, 0.0});
  head_ = 0;
}

void DeadTime::Reset() {
  std::fill(ring_.begin(), ring_.end(), Command{0.0, 0.0});
  head_ = 0;
}

Command DeadTime::Push(const Command& computed) {
  if (steps_ == 0) return computed;
  const Command out = ring_[head_];
  ring_[head_] = computed;
  head_ = head_ + 1 == ring_.size() ? 0 : head_ + 1;
  return out;
}

double LagAlpha(double dt, double tau) { return tau > 0.0 ? 1.0 - std::exp(-dt / tau) : 1.0; }

void ActuatorDynamics::Configure(const VehicleParams& vehicle, const PerturbParams& p) {
  vehicle_ = vehicle;
  steer_alpha_ = LagAlpha(vehicle.dt, p.steer_lag);
  accel_alpha_ = LagAlpha(vehicle.dt, p.accel_lag);
  bias_ = p.steer_bias_deg * kDegToRad;
}

void ActuatorDynamics::Reset(double initial_delta) {
  steer_command_ = initial_delta;
  accel_ = 0.0;
}

ActuatorDynamics::Output ActuatorDynamics::Step(double delta_req, double a_req, double delta_now) {
  const double max_rate = vehicle_.max_steer_rate(), max_steer = vehicle_.max_steer(), dt = vehicle_.dt;
  const double rate = std::clamp((delta_req - steer_command_) / dt, -max_rate, max_rate);
  steer_command_ = std::clamp(steer_command_ + rate * dt, -max_steer, max_steer);
  const double a_command = std::clamp(a_req, -vehicle_.max_accel, vehicle_.max_accel);
  accel_ += (a_command - accel_) * accel_alpha_;
  Output out;
  out.road_wheel = delta_now + bias_;
  out.accel = accel_;
  out.next_delta = delta_now + (steer_command_ - delta_now) * steer_alpha_;
  return out;
}

}  // namespace pf
