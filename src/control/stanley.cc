#include "control/stanley.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "track/local_projection.h"

namespace pf {

const RangeTable<StanleyParams>& StanleyParams::Ranges() {
  using P = StanleyParams;
  static const RangeTable<P> table = {
      {"stanley.k", &P::k, Range::Closed(0.0, 100.0).Unit("1/s")},
      {"stanley.k_soft", &P::k_soft, Range::Closed(0.0, 100.0).Unit("m/s")},
      {"stanley.k_heading", &P::k_heading, Range::Closed(0.0, 10.0)},
      {"stanley.offset_compensation", &P::offset_compensation, Range::Closed(0.0, 2.0)},
      {"stanley.k_ff", &P::k_ff, Range::Closed(0.0, 5.0)},
      {"stanley.preview_time", &P::preview_time, Range::Closed(0.0, 5.0).Unit("s")},
      {"stanley.curvature_window", &P::curvature_window, Range::Closed(0.5, 20.0).Unit("m")},
      {"stanley.discrete_heading", &P::discrete_heading, Range::Closed(0.0, 1.0)},
      {"stanley.delay_compensation", &P::delay_compensation, DelayCompensationRange()},
  };
  return table;
}

std::string StanleyParams::Validate() const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  return speed.Validate("stanley");
}

StanleyController::StanleyController(const StanleyParams& p) : p_(p) {
  const std::string err = p.Validate();
  if (!err.empty()) throw Error(err);
}

void StanleyController::Reset(const ControlInput& in) {
  predictor_.Configure(p_.delay_compensation, in.vehicle.dt);
}

Action StanleyController::Act(const ControlInput& in) {
  if (!predictor_.active()) return Law(in, in.state, in.projection);
  // The law acts on the state the car will have when this command arrives.
  const VehicleState ahead = predictor_.Predict(in.state, in.vehicle);
  const Projection rear = ProjectPredicted(in, ahead, predictor_.steps());
  const Action a = Law(in, ahead, rear);
  predictor_.Record(a);
  return a;
}

Action StanleyController::Law(const ControlInput& in, const VehicleState& st, const Projection& rear) const {
  const VehicleParams& vp = in.vehicle;
  const Path& path = in.path;
  const double L = vp.wheelbase;
  const double v = std::max(st.v, 0.0);

  // In the Euler model the heading theta_t is the direction of the next
  // step's chord; the direction of travel at the sample itself lies half a
  // step's turn behind it. The front axle is placed along that direction.
  const double turn = v * std::tan(st.delta) / L * vp.dt;
  const double heading = st.theta - 0.5 * p_.discrete_heading * turn;
  const double fx = st.x + L * std::cos(heading);
  const double fy = st.y + L * std::sin(heading);
  const LocalProjection front =
      ProjectLocal(path, fx, fy, rear.segment, rear.s + L + rear.cte + 3.0);

  const double kappa = PathCurvature(path, front.s, p_.curvature_window);
  // Steady state on a circle of curvature kappa with the rear axle on it and
  // tangent to it: the front axle is e_ss left of the path (outside the
  // curve) and the heading error at the front axle equals the steering angle
  // atan(L kappa).
  const double e_ss = -kappa * L * L / (1.0 + std::sqrt(1.0 + kappa * kappa * L * L));
  const double theta_ss = std::atan(L * kappa);
  const double e = front.lateral - p_.offset_compensation * e_ss;
  const double theta_e = WrapAngle(front.heading_smooth - heading);

  // Textbook Stanley when k_heading = 1, k_ff = 0, offset_compensation = 0.
  double delta = p_.k_heading * (theta_e - theta_ss) + theta_ss + std::atan2(-p_.k * e, p_.k_soft + v);
  if (p_.k_ff > 0.0) {
    const double kappa_ahead = PathCurvature(path, rear.s + v * p_.preview_time, p_.curvature_window);
    delta += p_.k_ff * (std::atan(L * kappa_ahead) - theta_ss);
  }
  const ControlInput at{st, path, rear, vp, in.time, in.observation};
  return {std::clamp(delta / vp.max_steer(), -1.0, 1.0), SpeedCommand(p_.speed, at)};
}

}  // namespace pf
