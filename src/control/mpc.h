// Nonlinear model predictive control of steering and acceleration.
//
// Model: exactly the vehicle of docs/environment.md (explicit Euler, step dt),
// state x = (x, y, theta, v, delta) of the rear axle, control
// u = (steering rate r, acceleration a). The limits are hard constraints:
//   |r| <= max_steer_rate, |a| <= max_accel, and |delta| <= max_steer, the
//   last as the state-dependent bound (-max_steer - delta)/dt <= r <=
//   (max_steer - delta)/dt, so the model's clip never acts inside the plan
//   and the plan is exactly what the car will do. The plan also never brakes
//   below 0.5 m/s (a stopped car ends the episode, so stopping must not look
//   like a way to keep the error small); a slower car may only hold or gain speed.
// The first planned control is sent as delta_req = delta + r * dt and
// a_req = a, which the model reproduces exactly (it is within the limits).
//
// Cost over the horizon k = 1..N (the state after k steps), the metrics of
// docs/environment.md themselves plus small regularisers:
//   w_cte * e_k^2 + w_speed * (v_k - v_ref(s_k))^2 + w_heading * (theta_k - psi(s_k))^2
//   + w_steer_rate * (r_k / max_steer_rate)^2 + w_accel * (a_k / max_accel)^2,
// the state terms of step N multiplied by terminal_weight. e_k, s_k and
// psi(s_k) come from projecting the predicted rear-axle position onto the
// path (mpc_path.h), i.e. e_k is the cross-track error the evaluation will
// measure at that step; the reference point of step k is not a fixed
// time-indexed point but the nearest point of the path, so a car that runs
// ahead of or behind a time schedule is not pulled sideways.
//
// The prediction model (control/mpc_model.h, one file each) is chosen by
// mpc.model and the actuator the MPC is told about:
//   "kinematic", no lags (the default): the exact vehicle above
//     (control/mpc_kinematic.h);
//   "kinematic" with mpc.steer_lag or mpc.accel_lag > 0: the same car behind
//     first-order lags of the steering angle and of the acceleration, with
//     the commanded angle and the lagged acceleration as states, in the
//     environment's actuator chain (control/mpc_kinematic_lag.h);
//   "dynamic": the single-track tire model of vehicle.model = "dynamic"
//     with the nominal parameters and mpc.friction, behind the same lags
//     (control/mpc_dynamic.h).
// What no sensor measures (the commanded angle, the lagged acceleration,
// the lateral velocity and yaw rate) the controller tracks by stepping its
// model through the commands it sent. With mpc.delay_compensation the plan
// starts from the state predicted through the commands already sent and not
// yet applied, through the lag states too (a Smith predictor in state form,
// as Autoware's input-delay compensation). With mpc.estimator = "kalman"
// the state planned from is an extended Kalman filter's on the same model
// (control/state_filter.h), which also estimates the wheelbase and a
// steering misalignment the plan then uses.
//
// Solver: iLQR with box-constrained controls (control/ilqr.h), in named
// steps over the model; every control step is warm-started from the
// previous plan shifted by one step.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "common/range_check.h"
#include "control/controller.h"
#include "control/ilqr.h"
#include "control/mpc_kinematic.h"
#include "control/speed_control.h"
#include "control/state_filter.h"

namespace pf {

struct MpcParams {
  // Weights from scripts/tune_controllers.sh on training seeds 0..49, horizon
  // and iterations checked on 0..99 (docs/controllers.md). Only the ratios
  // of the weights matter.
  int horizon = 30;              // [steps] prediction horizon (x dt = 3 s)
  int max_iterations = 10;       // iLQR iterations per control step (warm start)
  int cold_iterations = 50;      // iLQR iterations of the first step of an episode
  double tolerance = 1e-7;       // stop when the relative cost decrease is below this
  double w_cte = 100.0;          // [1/m^2] squared cross-track error
  double w_speed = 1.0;          // [s^2/m^2] squared speed error
  double w_heading = 0.1;        // [1/rad^2] squared heading error
  double w_steer_rate = 1e-5;    // per (rate / max_steer_rate)^2
  double w_accel = 0.002;        // per (a / max_accel)^2
  double terminal_weight = 1.0;  // multiplies the state cost of the last step
  // [s] nominal actuator dead time: the plan starts from the state predicted
  // through the commands already sent, on the prediction model (through
  // its lag states too); 0: off.
  double delay_compensation = 0.0;
  // [s] how far the plan reaches past the time the car, at its current
  // speed, gets to the path's end: near the end the horizon shrinks to that
  // (at least one step). Beyond the end there is no road to track, and a
  // plan that spends most of its horizon on the straight continuation of
  // the last segment turns out of a tight last curve too early
  // (docs/controllers.md). horizon x dt (3 s) or more: the full horizon
  // always, as in earlier versions.
  double plan_past_end = 0.0;
  // The prediction model: "kinematic" (instant actuators unless lags are
  // given) or "dynamic" (the single-track tire model, nominal parameters).
  std::string model = "kinematic";
  // [s] nominal first-order time constants of the steering angle and of the
  // acceleration behind their commands (docs/robustness.md); 0: not modelled.
  double steer_lag = 0.0;
  double accel_lag = 0.0;
  // Nominal road friction coefficient of the dynamic model.
  double friction = 1.0;
  // Gain of a constant-gain observer on the estimated pose and speed: each
  // step the state planned from is the model's prediction of it moved by
  // this share of the way to the estimate (1: the estimate as it is, the
  // default; smaller values smooth sensor noise and lag behind model error).
  double estimate_gain = 1.0;
  // The state planned from: "measured" (the estimate as the sensors give
  // it, through estimate_gain) or "kalman" (an extended Kalman filter on
  // the prediction model, control/state_filter.h, told the sensors' noise
  // and, with kalman_wheelbase_sigma > 0, estimating the wheelbase).
  std::string estimator = "measured";
  KalmanParams kalman;
  // Where the acceleration command comes from: "plan" (the plan's first
  // control, planned with the steering) or "speed" (the shared speed
  // controller below, a P loop on the speed error with the reference's
  // acceleration fed forward, as a production stack pairs a lateral MPC with
  // a longitudinal PID; the MPC then plans the steering and is told the
  // acceleration sent, Controller::Sent).
  std::string longitudinal = "plan";
  // The speed controller of longitudinal = "speed" (Stanley's defaults).
  SpeedControlParams speed{2.0, 0.0, 1.0};

  // Each field's range ("mpc.<key>"; the speed controller's: its own).
  static const RangeTable<MpcParams>& Ranges();
  // Empty if valid, else "mpc.<key> = <value>: <why>".
  std::string Validate() const;
};

struct MpcControl {
  double steer_rate = 0.0;  // [rad/s]
  double accel = 0.0;       // [m/s^2]
};

// The kinematic solver as the tests use it: IlqrSolver on the kinematic
// model, in the units of VehicleState.
class MpcSolver {
 public:
  explicit MpcSolver(const MpcParams& p);  // throws pf::Error if invalid

  void Reset() { solver_.Reset(); }
  // Plans from state x0 on `path`; returns the first control of the plan.
  MpcControl Solve(const Path& path, const VehicleParams& vp, const VehicleState& x0, std::size_t segment_hint);
  void Shift() { solver_.Shift(); }

  std::vector<MpcControl> plan() const;     // allocates: for tests
  std::vector<VehicleState> states() const;  // allocates: for tests
  const MpcStats& stats() const { return solver_.stats(); }
  const MpcParams& params() const { return p_; }

 private:
  MpcParams p_;
  IlqrSolver<KinematicModel> solver_;
};

// The prediction model's planner behind the controller: the model, its
// solver, the tracked actuator state and the commands not yet applied.
class MpcPlanner {
 public:
  virtual ~MpcPlanner() = default;
  virtual void Reset(const ControlInput& input) = 0;
  virtual Action Act(const ControlInput& input) = 0;
  // The command sent after the last Act instead of its own (Controller::Sent).
  virtual void Sent(const Action& sent) = 0;
  // Predicts through another dead time (at most the delay_compensation it
  // was made with) and lags from now on (MpcController::Retell).
  virtual void Retell(double delay, double steer_lag, double accel_lag, double dt) = 0;
  virtual const MpcStats& stats() const = 0;
  // The state the model predicts the car reaches after the last Act's
  // command (tests compare it with the environment's next state).
  virtual VehicleState predicted_next() const = 0;
  // The plan's controls and the states it predicts (the first state is
  // where the shifted plan starts); allocates: for tests.
  virtual std::vector<MpcControl> planned_controls() const = 0;
  virtual std::vector<VehicleState> planned_states() const = 0;
  virtual int state_size() const = 0;
};

class MpcController : public Controller {
 public:
  explicit MpcController(const MpcParams& p);  // throws pf::Error if invalid
  std::string name() const override { return "mpc"; }
  void Reset(const ControlInput& input) override;
  Action Act(const ControlInput& input) override;
  void Sent(const Action& sent) override { planner_->Sent(sent); }
  // Tells the MPC another actuator while it drives, e.g. an online
  // estimate (agent/adaptive_mpc.h): it predicts through `delay` [s] of the
  // commands it remembers (at most its mpc.delay_compensation) and plans
  // with the lags given. Needs the kinematic model with lags (mpc.steer_lag
  // or accel_lag > 0); holds until the next Retell (a Reset keeps it unless
  // the nominal vehicle changes, which makes a new planner).
  void Retell(double delay, double steer_lag, double accel_lag);

  const MpcStats& stats() const { return planner_->stats(); }
  const MpcParams& params() const { return p_; }
  const MpcPlanner& planner() const { return *planner_; }

 private:
  MpcParams p_;
  std::unique_ptr<MpcPlanner> planner_;  // made at Reset, for the nominal vehicle given there
  VehicleParams planner_vehicle_;
};

// The solver's settings from the MPC's.
IlqrSettings IlqrSettingsOf(const MpcParams& p);

}  // namespace pf
