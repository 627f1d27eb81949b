#include "control/pure_pursuit.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace pf {

std::string PurePursuitParams::Validate() const {
  if (!(k >= 0.0 && k <= 10.0)) return "pure_pursuit.k = " + std::to_string(k) + ": must be in [0, 10] s";
  if (!(lfc > 0.0 && lfc <= 100.0)) return "pure_pursuit.lfc = " + std::to_string(lfc) + ": must be in (0, 100] m";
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
