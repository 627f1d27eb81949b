// The MPC's dynamic single-track model: the simulator's tire model
// (sim/dynamic_bicycle.h, vehicle.model = "dynamic") with the nominal
// vehicle's parameters and a nominal road friction (mpc.friction), behind
// the actuator chain of the kinematic lag model (control/mpc_kinematic_lag.h;
// lags of 0 are no lags). State x = (x, y, theta, v, delta, c, a, v_lat, r):
// the rear axle's pose and longitudinal speed, the steering angle, the
// commanded angle, the lagged acceleration, the lateral velocity of the
// centre of gravity and the yaw rate. The step is the simulator's own
// (StepDynamicBicycle, with its sub-steps and its blend into the kinematic
// model at low speed), so the model is exact when told the true car; its
// Jacobians are forward differences of that step. Neither v_lat nor r is
// in the estimated state: the controller tracks them with the model.
#pragma once

#include <cmath>

#include "control/mpc_model.h"
#include "sim/actuators.h"
#include "sim/dynamic_bicycle.h"

namespace pf {

class DynamicModel {
 public:
  static constexpr int kStates = 9;
  using State = Eigen::Matrix<double, kStates, 1>;
  enum { X = 0, Y = 1, TH = 2, V = 3, D = 4, C = 5, A = 6, VLAT = 7, R = 8 };
  static constexpr int kSteerCommand = C;  // the angle the steering rate acts on

  DynamicModel(const VehicleParams& vp, double steer_lag, double accel_lag, double friction)
      : lim_(MpcLimits::Of(vp)),
        params_(vp.dynamic),
        mu_(friction),
        alpha_s_(LagAlpha(vp.dt, steer_lag)),
        alpha_a_(LagAlpha(vp.dt, accel_lag)) {}

  const MpcLimits& limits() const { return lim_; }

  void Bounds(const State& x, MpcVec2* lo, MpcVec2* hi) const {
    SteerRateBounds(lim_, x[C], &(*lo)[0], &(*hi)[0]);
    AccelBounds(lim_, x[V], x[A], alpha_a_, &(*lo)[1], &(*hi)[1]);
  }

  State Step(const State& x, const MpcVec2& u) const {
    const double c = std::clamp(x[C] + u[0] * lim_.dt, -lim_.max_steer, lim_.max_steer);
    const double a_cmd = std::clamp(u[1], -lim_.max_accel, lim_.max_accel);
    const double a = x[A] + (a_cmd - x[A]) * alpha_a_;
    VehicleState s{x[X], x[Y], x[TH], x[V], x[D]};
    DynamicState d{x[VLAT], x[R]};
    StepDynamicBicycle(params_, lim_.L, mu_, lim_.dt, x[D], a, &s, &d);
    State n;
    n << s.x, s.y, s.theta, s.v, x[D] + (c - x[D]) * alpha_s_, c, a, d.v_lat, d.yaw_rate;
    return n;
  }

  // Forward differences of Step, each coordinate perturbed by 1e-6 of its
  // scale.
  void Linearise(const State& x, const MpcVec2& u, MpcJacobians<kStates>* j) const {
    const State f0 = Step(x, u);
    for (int i = 0; i < kStates; ++i) {
      State xp = x;
      const double h = 1e-6 * std::max(1.0, std::abs(x[i]));
      xp[i] += h;
      j->A.col(i) = (Step(xp, u) - f0) / h;
    }
    for (int i = 0; i < 2; ++i) {
      MpcVec2 up = u;
      const double h = 1e-6 * std::max(1.0, std::abs(u[i]));
      up[i] += h;
      j->B.col(i) = (Step(x, up) - f0) / h;
    }
  }

  MpcVec2 ControlOf(const State& x, const Action& command) const {
    const double rate = std::clamp((command[0] * lim_.max_steer - x[C]) / lim_.dt, -lim_.max_rate, lim_.max_rate);
    return MpcVec2(rate, std::clamp(command[1] * lim_.max_accel, -lim_.max_accel, lim_.max_accel));
  }
  Action CommandOf(const State& x, const MpcVec2& u) const {
    const double c_req = std::clamp(x[C] + u[0] * lim_.dt, -lim_.max_steer, lim_.max_steer);
    return Action{std::clamp(c_req / lim_.max_steer, -1.0, 1.0), std::clamp(u[1] / lim_.max_accel, -1.0, 1.0)};
  }
  State Apply(const State& x, const Action& command) const { return Step(x, ControlOf(x, command)); }

  State FromEstimate(const VehicleState& est, const State& tracked) const {
    State x = tracked;
    x[X] = est.x;
    x[Y] = est.y;
    x[TH] = est.theta;
    x[V] = est.v;
    x[D] = est.delta;
    return x;
  }
  // As the environment starts a dynamic car: the actuators at the initial
  // angle, no acceleration, the kinematic model's lateral velocity and yaw rate.
  State Initial(const VehicleState& est) const {
    const DynamicState d = KinematicDynamicState(params_, lim_.L, mu_, est.delta, est.v);
    State x;
    x << est.x, est.y, est.theta, est.v, est.delta, est.delta, 0.0, d.v_lat, d.yaw_rate;
    return x;
  }
  VehicleState Vehicle(const State& x) const { return VehicleState{x[X], x[Y], x[TH], x[V], x[D]}; }

 private:
  MpcLimits lim_;
  DynamicVehicleParams params_;
  double mu_;
  double alpha_s_, alpha_a_;
};

}  // namespace pf
