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
// Solver: iLQR (Gauss-Newton DDP) with box-constrained controls in the
// manner of control-limited DDP (Tassa, Mansard, Todorov 2014): every
// backward step solves the 2-D box QP of the control update exactly (by its
// active sets) and leaves the clamped directions out of the feedback gain;
// the forward pass clamps to the bounds at the new state; Levenberg-Marquardt
// regularisation and a backtracking line search. Each control step is
// warm-started from the previous plan shifted by one step.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "control/controller.h"
#include "control/delay_predictor.h"

namespace pf {

struct MpcParams {
  // Weights from scripts/tune_controllers.sh on training seeds 0..49, horizon
  // and iterations checked on 0..99 (docs/controllers.md). Only the ratios
  // of the weights matter.
  int horizon = 30;              // [steps] prediction horizon (x dt = 3 s), in [1, 200]
  int max_iterations = 10;       // iLQR iterations per control step (warm start), in [1, 1000]
  int cold_iterations = 50;      // iLQR iterations of the first step of an episode, in [1, 10000]
  double tolerance = 1e-7;       // stop when the relative cost decrease is below this, in [0, 1]
  double w_cte = 100.0;          // [1/m^2] squared cross-track error, in (0, 1e6]
  double w_speed = 1.0;          // [s^2/m^2] squared speed error, in [0, 1e6]
  double w_heading = 0.1;        // [1/rad^2] squared heading error, in [0, 1e6]
  double w_steer_rate = 1e-5;    // per (rate / max_steer_rate)^2, in [0, 1e6]
  double w_accel = 0.002;        // per (a / max_accel)^2, in [0, 1e6]
  double terminal_weight = 1.0;  // multiplies the state cost of the last step, in [0, 1e6]
  // [s] nominal actuator dead time: the plan starts from the state predicted
  // through the commands already sent (control/delay_predictor.h); 0: off.
  double delay_compensation = 0.0;  // in [0, 1]
  // [s] how far the plan reaches past the time the car, at its current
  // speed, gets to the path's end: near the end the horizon shrinks to that
  // (at least one step). Beyond the end there is no road to track, and a
  // plan that spends most of its horizon on the straight continuation of
  // the last segment turns out of a tight last curve too early
  // (docs/controllers.md). horizon x dt (3 s) or more: the full horizon
  // always, as in earlier versions.
  double plan_past_end = 0.0;  // in [0, 20]

  // Empty if valid, else "mpc.<key> = <value>: <why>".
  std::string Validate() const;
};

struct MpcControl {
  double steer_rate = 0.0;  // [rad/s]
  double accel = 0.0;       // [m/s^2]
};

struct MpcStats {
  int iterations = 0;       // iLQR iterations of the last solve
  double cost = 0.0;        // cost of the returned plan
  double initial_cost = 0.0;  // cost of the warm start
  double solve_seconds = 0.0;
};

// The optimiser, independent of the environment (tests and benchmarks use it
// directly). Keeps its plan between calls for the warm start.
class MpcSolver {
 public:
  explicit MpcSolver(const MpcParams& p);  // throws pf::Error if invalid

  // Forgets the plan: the next Solve starts cold (zero controls) and runs
  // cold_iterations.
  void Reset();

  // Plans from state x0 on `path`; `segment_hint` is a path segment at or
  // behind the rear axle's projection (e.g. the env's projection.segment).
  // Returns the first control of the plan. After the call, plan() holds
  // horizon controls and states() horizon + 1 states (states()[0] = x0).
  MpcControl Solve(const Path& path, const VehicleParams& vp, const VehicleState& x0,
                   std::size_t segment_hint);

  // Drops the first control of the plan (it has been applied) so that the
  // next Solve starts from the rest, shifted by one step.
  void Shift();

  const std::vector<MpcControl>& plan() const { return u_; }
  const std::vector<VehicleState>& states() const { return x_; }
  const MpcStats& stats() const { return stats_; }
  const MpcParams& params() const { return p_; }

 private:
  MpcParams p_;
  std::vector<MpcControl> u_;
  std::vector<VehicleState> x_;
  bool warm_ = false;
  MpcStats stats_;
};

class MpcController : public Controller {
 public:
  explicit MpcController(const MpcParams& p);  // throws pf::Error if invalid
  std::string name() const override { return "mpc"; }
  void Reset(const ControlInput& input) override;
  Action Act(const ControlInput& input) override;

  const MpcSolver& solver() const { return solver_; }

 private:
  MpcSolver solver_;
  DelayPredictor predictor_;
};

}  // namespace pf
