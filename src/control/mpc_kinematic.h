// The MPC's kinematic bicycle with instant actuators: exactly the vehicle of
// docs/environment.md (explicit Euler, step dt), state x = (x, y, theta, v,
// delta) of the rear axle. The steering angle follows its command at once
// (within the rate limit), the acceleration too: the paper's world, and
// mpc.model = "kinematic" with no lags (the default).
#pragma once

#include <cmath>

#include "control/mpc_model.h"

namespace pf {

class KinematicModel {
 public:
  static constexpr int kStates = 5;
  using State = Eigen::Matrix<double, kStates, 1>;
  enum { X = 0, Y = 1, TH = 2, V = 3, D = 4 };
  static constexpr int kSteerCommand = D;  // the angle the steering rate acts on

  explicit KinematicModel(const VehicleParams& vp) : vp_(vp), lim_(MpcLimits::Of(vp)) {}

  const MpcLimits& limits() const { return lim_; }
  // Plans with another wheelbase [m] and a road-wheel angle that is the
  // steering angle plus `bias` [rad] (estimates of them: control/state_filter.h).
  void SetWheelbase(double L) { lim_.L = vp_.wheelbase = L; }
  void SetSteerBias(double bias) { bias_ = bias; }

  // Bounds of the control at x: the rate limit, the steering limit as a
  // bound on the rate, and the speed floor.
  void Bounds(const State& x, MpcVec2* lo, MpcVec2* hi) const {
    SteerRateBounds(lim_, x[D], &(*lo)[0], &(*hi)[0]);
    AccelBounds(lim_, x[V], 0.0, 1.0, &(*lo)[1], &(*hi)[1]);
  }

  // The model of docs/environment.md with the rate and acceleration already within the limits.
  State Step(const State& x, const MpcVec2& u) const {
    State n;
    n[X] = x[X] + x[V] * std::cos(x[TH]) * lim_.dt;
    n[Y] = x[Y] + x[V] * std::sin(x[TH]) * lim_.dt;
    n[TH] = x[TH] + x[V] * std::tan(x[D] + bias_) / lim_.L * lim_.dt;
    n[V] = x[V] + u[1] * lim_.dt;
    n[D] = std::clamp(x[D] + u[0] * lim_.dt, -lim_.max_steer, lim_.max_steer);
    return n;
  }

  void Linearise(const State& x, const MpcVec2& /*u*/, MpcJacobians<kStates>* j) const {
    const double c = std::cos(x[TH]), s = std::sin(x[TH]), t = std::tan(x[D] + bias_);
    auto& A = j->A;
    auto& B = j->B;
    A.setIdentity();
    A(X, TH) = -x[V] * s * lim_.dt;
    A(X, V) = c * lim_.dt;
    A(Y, TH) = x[V] * c * lim_.dt;
    A(Y, V) = s * lim_.dt;
    A(TH, V) = t / lim_.L * lim_.dt;
    A(TH, D) = x[V] * (1.0 + t * t) / lim_.L * lim_.dt;
    B.setZero();
    B(D, 0) = lim_.dt;
    B(V, 1) = lim_.dt;
  }

  // The plan keeps |delta| <= max_steer; the clamp only guards rounding.
  Action CommandOf(const State& x, const MpcVec2& u) const {
    const double delta_req = std::clamp(x[D] + u[0] * lim_.dt, -lim_.max_steer, lim_.max_steer);
    return Action{std::clamp(delta_req / lim_.max_steer, -1.0, 1.0), std::clamp(u[1] / lim_.max_accel, -1.0, 1.0)};
  }

  // Everything is measured: the tracked state is not used.
  State FromEstimate(const VehicleState& est, const State& /*tracked*/) const { return Of(est); }
  State Initial(const VehicleState& est) const { return Of(est); }
  static VehicleState Vehicle(const State& x) { return VehicleState{x[X], x[Y], x[TH], x[V], x[D]}; }

  // The state after a normalised command, exactly as the environment steps
  // the ideal car (sim/vehicle.h): the dead-time predictor rolls through
  // the pending commands with it.
  State Apply(const State& x, const Action& command) const {
    State n = Of(StepVehicle(vp_, Vehicle(x), command[0] * vp_.max_steer(), command[1] * vp_.max_accel));
    if (bias_ != 0.0) n[TH] = x[TH] + x[V] * std::tan(x[D] + bias_) / lim_.L * lim_.dt;
    return n;
  }

 private:
  static State Of(const VehicleState& s) { return State(s.x, s.y, s.theta, s.v, s.delta); }

  VehicleParams vp_;
  MpcLimits lim_;
  double bias_ = 0.0;  // [rad] road-wheel angle minus the steering angle
};

}  // namespace pf
