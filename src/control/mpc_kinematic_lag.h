// The MPC's kinematic bicycle behind first-order actuator lags: the chain of
// the environment's actuators (sim/actuators.h, docs/robustness.md) with the
// nominal time constants the MPC is told (mpc.steer_lag, mpc.accel_lag).
// State x = (x, y, theta, v, delta, c, a): the pose and speed of the rear
// axle, the steering angle delta, the commanded steering angle c (after the
// rate and angle limits) and the lagged acceleration a. One step of dt,
// with the control u = (r, a_cmd):
//   c'     = c + r dt                       (|r| <= max rate, |c'| <= max steer: Bounds)
//   delta' = delta + (c' - delta) alpha_s   alpha = 1 - exp(-dt / tau), 1 without lag
//   a'     = a + (a_cmd - a) alpha_a        (|a_cmd| <= max accel)
//   pose   explicit Euler with delta (the angle at the start of the step)
//   v'     = v + a' dt                      (the acceleration of the step is the lagged one after its update)
// which is the environment's step when the lags and limits are the true ones
// (to rounding: the environment limits the rate of c to the requested angle).
// Neither c nor a is measured: the controller tracks them by stepping this
// model through the commands it sent (FromEstimate takes them from there).
// Autoware's mpc_lateral_controller plans on the same kind of model
// (vehicle_model_type "kinematics": the steering angle as a state with a
// first-order lag, steer_tau).
#pragma once

#include <cmath>

#include "control/mpc_model.h"
#include "sim/actuators.h"

namespace pf {

class KinematicLagModel {
 public:
  static constexpr int kStates = 7;
  using State = Eigen::Matrix<double, kStates, 1>;
  enum { X = 0, Y = 1, TH = 2, V = 3, D = 4, C = 5, A = 6 };
  static constexpr int kSteerCommand = C;  // the angle the steering rate acts on

  // steer_lag, accel_lag [s]: the nominal time constants (0: no lag).
  KinematicLagModel(const VehicleParams& vp, double steer_lag, double accel_lag)
      : act_(vp, LagAlpha(vp.dt, steer_lag), LagAlpha(vp.dt, accel_lag)), lim_(act_.limits()) {}

  const MpcLimits& limits() const { return lim_; }
  // Plans with another wheelbase [m] and a road-wheel angle that is the
  // steering angle plus `bias` [rad] (estimates of them: control/state_filter.h).
  void SetWheelbase(double L) { lim_.L = L; }
  void SetSteerBias(double bias) { bias_ = bias; }
  // Told other time constants [s] (MpcController::Retell).
  void SetLags(double steer_lag, double accel_lag) {
    act_.SetAlphas(LagAlpha(lim_.dt, steer_lag), LagAlpha(lim_.dt, accel_lag));
  }

  void Bounds(const State& x, MpcVec2* lo, MpcVec2* hi) const { act_.Bounds(x, lo, hi); }

  State Step(const State& x, const MpcVec2& u) const {
    double c, a;
    act_.Step(x, u, &c, &a);
    State n;
    n[X] = x[X] + x[V] * std::cos(x[TH]) * lim_.dt;
    n[Y] = x[Y] + x[V] * std::sin(x[TH]) * lim_.dt;
    n[TH] = x[TH] + x[V] * std::tan(x[D] + bias_) / lim_.L * lim_.dt;
    n[V] = x[V] + a * lim_.dt;
    n[D] = act_.LaggedSteer(x[D], c);
    n[C] = c;
    n[A] = a;
    return n;
  }

  void Linearise(const State& x, const MpcVec2& /*u*/, MpcJacobians<kStates>* j) const {
    const double co = std::cos(x[TH]), s = std::sin(x[TH]), t = std::tan(x[D] + bias_);
    const double alpha_s = act_.steer_alpha(), alpha_a = act_.accel_alpha();
    auto& A_ = j->A;
    auto& B_ = j->B;
    A_.setZero();
    A_(X, X) = A_(Y, Y) = A_(TH, TH) = A_(V, V) = 1.0;
    A_(X, TH) = -x[V] * s * lim_.dt;
    A_(X, V) = co * lim_.dt;
    A_(Y, TH) = x[V] * co * lim_.dt;
    A_(Y, V) = s * lim_.dt;
    A_(TH, V) = t / lim_.L * lim_.dt;
    A_(TH, D) = x[V] * (1.0 + t * t) / lim_.L * lim_.dt;
    // a' = (1 - alpha_a) a + alpha_a a_cmd; v' = v + a' dt.
    A_(A, A) = 1.0 - alpha_a;
    A_(V, A) = (1.0 - alpha_a) * lim_.dt;
    // c' = c + r dt; delta' = (1 - alpha_s) delta + alpha_s c'.
    A_(C, C) = 1.0;
    A_(D, D) = 1.0 - alpha_s;
    A_(D, C) = alpha_s;
    B_.setZero();
    B_(C, 0) = lim_.dt;
    B_(D, 0) = alpha_s * lim_.dt;
    B_(A, 1) = alpha_a;
    B_(V, 1) = alpha_a * lim_.dt;
  }

  Action CommandOf(const State& x, const MpcVec2& u) const { return act_.CommandOf(x, u); }
  State Apply(const State& x, const Action& command) const { return Step(x, act_.ControlOf(x, command)); }

  State FromEstimate(const VehicleState& est, const State& tracked) const { return WithEstimate(est, tracked); }
  // The environment's actuators start with the command at the initial
  // steering angle and no acceleration.
  State Initial(const VehicleState& est) const {
    State x;
    x << est.x, est.y, est.theta, est.v, est.delta, est.delta, 0.0;
    return x;
  }
  VehicleState Vehicle(const State& x) const { return VehicleState{x[X], x[Y], x[TH], x[V], x[D]}; }

 private:
  LaggedActuator<C, A> act_;
  MpcLimits lim_;
  double bias_ = 0.0;  // [rad] road-wheel angle minus the steering angle
};

}  // namespace pf
