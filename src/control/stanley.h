// Stanley steering (Hoffmann et al. 2007, Thrun et al. 2006) with the shared
// speed controller.
//
// The textbook law acts on the front axle's signed cross-track error e (> 0
// when the front axle is left of the path) and the heading error
// theta_e = psi_path(s_front) - theta:
//     delta = theta_e + atan2(-k * e, k_soft + v).
// With the 40 deg/s steering-rate limit, 0.1 s steps and the 6-9 m radius
// curves of the fast generated paths, that law (k = 0.5) leaves 96 % of the
// training tracks; this controller keeps its structure and adds what a
// reactive law legitimately can (all of it zero on a straight path):
//     delta = k_heading * (theta_e - theta_ss) + theta_ss
//           + atan2(-k * (e - offset_compensation * e_ss), k_soft + v)
//           + k_ff * (atan(L kappa(s_rear + v * preview_time)) - theta_ss)
// with kappa_f the path's curvature at the front axle's projection,
//   theta_ss = atan(L kappa_f)   the heading error (and steering angle) of
//                                steady cornering with the rear axle on the path,
//   e_ss = -kappa_f L^2 / (1 + sqrt(1 + kappa_f^2 L^2))  the front axle's
//                                offset in that steady state.
// k_heading < 1 damps the heading loop, which the one-step actuator delay
// makes oscillatory at speed, without changing the steady state; the last
// term is a curvature feed-forward read preview_time ahead of the rear axle
// (the wheel has to start turning before the curve arrives); with
// offset_compensation = 1 the fixed point is the rear axle on the path, with
// 0 the front axle (textbook), which runs the rear axle L^2 kappa / 2 inside
// the curve (tuning chose 0.9).
// theta is taken as the direction of travel at the sample, half a step's
// turn behind the Euler model's heading (discrete_heading = 1), which on a
// 20 m radius circle at 8 m/s otherwise biases the rear axle 0.1 m outwards.
// Textbook Stanley is k_heading = 1, k_ff = 0, offset_compensation = 0,
// discrete_heading = 0, k_soft = 0. Curvatures are those of the polyline (mpc_path.h,
// PathCurvature) over a window of +/- curvature_window metres; the heading
// is the path's heading interpolated between segment middles.
#pragma once

#include <string>

#include "control/controller.h"
#include "control/delay_predictor.h"
#include "control/speed_control.h"

namespace pf {

struct StanleyParams {
  // Defaults from scripts/tune_controllers.sh on training seeds 0..99,
  // checked on 0..399 (docs/controllers.md).
  double k = 0.7;                  // [1/s] cross-track gain
  double k_soft = 4.4;             // [m/s] softening speed
  double k_heading = 0.4;          // heading-error gain about the steady state
  double offset_compensation = 0.9;  // weight of e_ss (0 = textbook)
  double k_ff = 0.5;               // weight of the previewed curvature feed-forward
  double preview_time = 0.28;      // [s] preview of the feed-forward
  double curvature_window = 2.3;   // [m] half window of the curvature estimate
  // Weight of the discrete-time heading correction: the Euler model's theta
  // is the direction of the next step, the direction of travel at the sample
  // is theta - v tan(delta) dt / (2 L); 0 = textbook (continuous time).
  double discrete_heading = 1.0;
  // Shared speed controller (speed_kp, speed_preview_time, speed_feedforward):
  // no preview, the reference's acceleration fed forward exactly.
  SpeedControlParams speed{2.0, 0.0, 1.0};
  // [s] nominal actuator dead time the controller predicts through with its
  // own model before applying the law (control/delay_predictor.h); 0: off.
  double delay_compensation = 0.0;

  // Each field's range ("stanley.<key>"; the speed controller's: its own).
  static const RangeTable<StanleyParams>& Ranges();
  // Empty if valid, else "stanley.<key> = <value>: <why>".
  std::string Validate() const;
};

class StanleyController : public Controller {
 public:
  explicit StanleyController(const StanleyParams& p);  // throws pf::Error if invalid
  std::string name() const override { return "stanley"; }
  void Reset(const ControlInput& input) override;
  Action Act(const ControlInput& input) override;
  void Sent(const Action& sent) override { predictor_.ReplaceNewest(sent); }

  const StanleyParams& params() const { return p_; }

 private:
  Action Law(const ControlInput& in, const VehicleState& st, const Projection& rear) const;

  StanleyParams p_;
  DelayPredictor predictor_;
};

}  // namespace pf
