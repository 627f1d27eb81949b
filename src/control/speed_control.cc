#include "control/speed_control.h"

#include <algorithm>
#include <cmath>

namespace pf {

std::string SpeedControlParams::Validate(const std::string& section) const {
  if (!(kp >= 0.0 && kp <= 100.0)) return section + ".speed_kp = " + std::to_string(kp) + ": must be in [0, 100]";
  if (!(preview_time >= 0.0 && preview_time <= 10.0))
    return section + ".speed_preview_time = " + std::to_string(preview_time) + ": must be in [0, 10] s";
  if (!(feedforward >= 0.0 && feedforward <= 2.0))
    return section + ".speed_feedforward = " + std::to_string(feedforward) + ": must be in [0, 2]";
  return {};
}

double SpeedCommand(const SpeedControlParams& p, const ControlInput& in) {
  const Path& path = in.path;
  const VehicleState& st = in.state;
  const double s = in.projection.s;
  const double s_ahead = s + std::max(st.v, 0.0) * p.preview_time;
  const double v_target = path.VRefAt(s_ahead);
  // Reference acceleration along the path: dv/dt = dv/ds * v.
  const double ds = std::max(st.v * in.vehicle.dt, 0.1);
  const double dv_ds = (path.VRefAt(s_ahead + ds) - v_target) / ds;
  const double a = p.kp * (v_target - st.v) + p.feedforward * dv_ds * st.v;
  return std::clamp(a / in.vehicle.max_accel, -1.0, 1.0);
}

}  // namespace pf
