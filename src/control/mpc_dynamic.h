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
      : act_(vp, LagAlpha(vp.dt, steer_lag), LagAlpha(vp.dt, accel_lag)),
        lim_(act_.limits()),
        params_(vp.dynamic),
        mu_(friction) {}

  const MpcLimits& limits() const { return lim_; }
  // Plans with another wheelbase [m] and a road-wheel angle that is the
  // steering angle plus `bias` [rad] (estimates of them: control/state_filter.h).
  void SetWheelbase(double L) { lim_.L = L; }
  void SetSteerBias(double bias) { bias_ = bias; }

  void Bounds(const State& x, MpcVec2* lo, MpcVec2* hi) const { act_.Bounds(x, lo, hi); }

  State Step(const State& x, const MpcVec2& u) const {
    double c, a;
    act_.Step(x, u, &c, &a);
    VehicleState s{x[X], x[Y], x[TH], x[V], x[D]};
    DynamicState d{x[VLAT], x[R]};
    StepDynamicBicycle(params_, lim_.L, mu_, lim_.dt, x[D] + bias_, a, &s, &d);
    State n;
    n << s.x, s.y, s.theta, s.v, act_.LaggedSteer(x[D], c), c, a, d.v_lat, d.yaw_rate;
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

  Action CommandOf(const State& x, const MpcVec2& u) const { return act_.CommandOf(x, u); }
  State Apply(const State& x, const Action& command) const { return Step(x, act_.ControlOf(x, command)); }

  State FromEstimate(const VehicleState& est, const State& tracked) const { return WithEstimate(est, tracked); }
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
  LaggedActuator<C, A> act_;
  MpcLimits lim_;
  DynamicVehicleParams params_;
  double mu_;
  double bias_ = 0.0;  // [rad] road-wheel angle minus the steering angle
};

}  // namespace pf
