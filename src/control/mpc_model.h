// The prediction models of the MPC (control/mpc.h), in the manner of
// Autoware's VehicleModelInterface: each is one file with a state size, a
// step, its linearisation and the bounds of the controls, and the iLQR
// solver (control/ilqr.h) knows nothing of which it plans on.
//
// Every model's state starts with the rear axle's pose and speed,
// x = (x, y, theta, v, ...): the tracking cost reads only those four. The
// control is u = (steering rate r, acceleration command a): r is the rate
// of the steering angle the actuator is commanded to (the angle itself
// where the steering is not lagged), a the acceleration asked for. The
// limits are hard constraints of the plan (Bounds), so the plan is what the
// modelled car can do.
//
// A model M provides
//   static constexpr int kStates;  and  using State = Eigen::Matrix<double, kStates, 1>;
//   State Step(const State& x, const Vec2& u) const;            one step of dt, u within Bounds(x)
//   void Linearise(const State& x, const Vec2& u, Jacobians*) const;   d Step / d(x, u)
//   void Bounds(const State& x, Vec2* lo, Vec2* hi) const;      the controls allowed at x
//   Action CommandOf(const State& x, const Vec2& u) const;       the normalised command giving u
//   State Apply(const State& x, const Action& command) const;    the state after a command, as the
//                                                               environment steps it (the dead-time predictor)
//   static constexpr int kSteerCommand;                          the index of the angle the rate acts on
//   State FromEstimate(const VehicleState& est, const State& tracked) const;
//       the state at the estimate: the measured pose, speed and steering angle from
//       `est`, what no sensor measures (the commanded angle, the lagged acceleration,
//       the lateral velocity and yaw rate) from the model's own tracked prediction
//   State Initial(const VehicleState& est) const;                the tracked state at an episode's start
//   VehicleState Vehicle(const State& x) const;                  the pose, speed and steering angle
#pragma once

#include <Eigen/Core>
#include <algorithm>

#include "control/observation.h"
#include "sim/vehicle.h"

namespace pf {

using MpcVec2 = Eigen::Matrix<double, 2, 1>;

// The slowest speed a plan brakes to: a stopped car ends the episode, so
// stopping must not look like a way to keep the error small; a slower car
// may only hold or gain speed.
constexpr double kMpcMinPlanSpeed = 0.5;  // [m/s]

// What every model takes from the nominal vehicle.
struct MpcLimits {
  double dt, L, max_steer, max_rate, max_accel;
  static MpcLimits Of(const VehicleParams& vp) {
    return {vp.dt, vp.wheelbase, vp.max_steer(), vp.max_steer_rate(), vp.max_accel};
  }
};

template <int N>
struct MpcJacobians {
  Eigen::Matrix<double, N, N> A;
  Eigen::Matrix<double, N, 2> B;
};

// The bounds of the acceleration command that keep the speed after the step
// at or above kMpcMinPlanSpeed (or, below it, keep it from falling), for an
// acceleration that reaches `accel + (a - accel) * alpha` within the step.
inline void AccelBounds(const MpcLimits& lim, double v, double accel, double alpha, double* lo, double* hi) {
  const double floor = std::min(0.0, (kMpcMinPlanSpeed - v) / lim.dt);  // the slowest change allowed
  *lo = std::max(-lim.max_accel, accel + (floor - accel) / alpha);
  *hi = lim.max_accel;
  if (*lo > *hi) *lo = *hi;
}

// The bounds of the steering rate r of an angle c that must stay within the
// steering limit after the step: the rate limit and (-max - c)/dt <= r <=
// (max - c)/dt.
inline void SteerRateBounds(const MpcLimits& lim, double c, double* lo, double* hi) {
  *lo = std::max(-lim.max_rate, (-lim.max_steer - c) / lim.dt);
  *hi = std::min(lim.max_rate, (lim.max_steer - c) / lim.dt);
  if (*lo > *hi) *lo = *hi = 0.5 * (*lo + *hi);
}

// The actuator chain of the lagged models (control/mpc_kinematic_lag.h,
// control/mpc_dynamic.h): the commanded steering angle at state index C and
// the lagged acceleration at index A are states; the control is the rate of
// the command and the acceleration command (mpc_kinematic_lag.h gives the
// equations).
template <int C, int A>
class LaggedActuator {
 public:
  LaggedActuator(const VehicleParams& vp, double steer_alpha, double accel_alpha)
      : lim_(MpcLimits::Of(vp)), alpha_s_(steer_alpha), alpha_a_(accel_alpha) {}

  const MpcLimits& limits() const { return lim_; }
  double steer_alpha() const { return alpha_s_; }
  double accel_alpha() const { return alpha_a_; }
  // Told other lags (MpcController::Retell).
  void SetAlphas(double steer_alpha, double accel_alpha) {
    alpha_s_ = steer_alpha;
    alpha_a_ = accel_alpha;
  }

  template <class State>
  void Bounds(const State& x, MpcVec2* lo, MpcVec2* hi) const {
    SteerRateBounds(lim_, x[C], &(*lo)[0], &(*hi)[0]);
    AccelBounds(lim_, x[3], x[A], alpha_a_, &(*lo)[1], &(*hi)[1]);
  }
  // The commanded angle and the acceleration after a step with control u.
  template <class State>
  void Step(const State& x, const MpcVec2& u, double* c, double* a) const {
    *c = std::clamp(x[C] + u[0] * lim_.dt, -lim_.max_steer, lim_.max_steer);
    const double a_cmd = std::clamp(u[1], -lim_.max_accel, lim_.max_accel);
    *a = x[A] + (a_cmd - x[A]) * alpha_a_;
  }
  // The steering angle after a step whose command ends at c.
  double LaggedSteer(double delta, double c) const { return delta + (c - delta) * alpha_s_; }

  // The environment's actuator: the rate of the command to the requested
  // angle, clamped to the rate limit.
  template <class State>
  MpcVec2 ControlOf(const State& x, const Action& command) const {
    const double rate = std::clamp((command[0] * lim_.max_steer - x[C]) / lim_.dt, -lim_.max_rate, lim_.max_rate);
    return MpcVec2(rate, std::clamp(command[1] * lim_.max_accel, -lim_.max_accel, lim_.max_accel));
  }
  template <class State>
  Action CommandOf(const State& x, const MpcVec2& u) const {
    const double c_req = std::clamp(x[C] + u[0] * lim_.dt, -lim_.max_steer, lim_.max_steer);
    return Action{std::clamp(c_req / lim_.max_steer, -1.0, 1.0), std::clamp(u[1] / lim_.max_accel, -1.0, 1.0)};
  }

 private:
  MpcLimits lim_;
  double alpha_s_, alpha_a_;
};

// A model state with the measured part (pose, speed, steering angle: the
// first five) from the estimate and the rest from `tracked`.
template <class State>
State WithEstimate(const VehicleState& est, State tracked) {
  tracked[0] = est.x;
  tracked[1] = est.y;
  tracked[2] = est.theta;
  tracked[3] = est.v;
  tracked[4] = est.delta;
  return tracked;
}

}  // namespace pf
