#include "control/speed_control.h"

#include <algorithm>
#include <cmath>

namespace pf {

const RangeTable<SpeedControlParams>& SpeedControlParams::Ranges() {
  using P = SpeedControlParams;
  static const RangeTable<P> table = {
      {"speed_kp", &P::kp, Range::Closed(0.0, 100.0)},
      {"speed_preview_time", &P::preview_time, Range::Closed(0.0, 10.0).Unit("s")},
      {"speed_feedforward", &P::feedforward, Range::Closed(0.0, 2.0)},
  };
  return table;
}

std::string SpeedControlParams::Validate(const std::string& section) const {
  return CheckRanges(*this, Ranges(), section + ".");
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
