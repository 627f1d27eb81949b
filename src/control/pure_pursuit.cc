#include "control/pure_pursuit.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace pf {

const RangeTable<PurePursuitParams>& PurePursuitParams::Ranges() {
  static const RangeTable<PurePursuitParams> table = {
      {"pure_pursuit.k", &PurePursuitParams::k, Range::Closed(0.0, 10.0).Unit("s")},
      {"pure_pursuit.lfc", &PurePursuitParams::lfc, Range::OpenLow(0.0, 100.0).Unit("m")},
  };
  return table;
}

std::string PurePursuitParams::Validate() const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  return speed.Validate("pure_pursuit");
}

PurePursuitController::PurePursuitController(const PurePursuitParams& p) : p_(p) {
  const std::string err = p.Validate();
  if (!err.empty()) throw Error(err);
}

Action PurePursuitController::Act(const ControlInput& in) {
  const VehicleState& st = in.state;
  const VehicleParams& vp = in.vehicle;
  const double ld = p_.k * std::max(st.v, 0.0) + p_.lfc;
  double tx, ty;
  in.path.PointAt(in.projection.s + ld, &tx, &ty);
  const double alpha = std::atan2(ty - st.y, tx - st.x) - st.theta;
  const double dist = std::max(std::hypot(tx - st.x, ty - st.y), 1e-6);
  const double delta = std::atan2(2.0 * vp.wheelbase * std::sin(alpha), dist);
  return {std::clamp(delta / vp.max_steer(), -1.0, 1.0), SpeedCommand(p_.speed, in)};
}

}  // namespace pf
