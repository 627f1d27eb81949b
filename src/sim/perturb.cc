#include "sim/perturb.h"

#include <cmath>

namespace pf {

int PerturbParams::DelaySteps(double dt) const {
  return static_cast<int>(std::lround(action_delay / dt));
}

std::string CheckWholeSteps(const std::string& name, double seconds, double dt) {
  if (std::abs(seconds / dt - std::round(seconds / dt)) <= 1e-6) return {};
  return ValueError(name, seconds, "must be a whole multiple of vehicle.dt");
}

const RangeTable<PerturbParams>& PerturbParams::Ranges() {
  using P = PerturbParams;
  static const RangeTable<P> table = {
      {"perturb.action_delay", &P::action_delay, Range::Closed(0.0, 1.0).Unit("s")},  // and whole steps
      {"perturb.steer_lag", &P::steer_lag, Range::Closed(0.0, 5.0).Unit("s")},
      {"perturb.accel_lag", &P::accel_lag, Range::Closed(0.0, 5.0).Unit("s")},
      {"perturb.steer_bias_deg", &P::steer_bias_deg, Range::Closed(-10.0, 10.0).Unit("deg")},
      {"perturb.pose_noise", &P::pose_noise, Range::Closed(0.0, 5.0).Unit("m")},
      {"perturb.heading_noise", &P::heading_noise, Range::Closed(0.0, 0.5).Unit("rad")},
      {"perturb.speed_noise", &P::speed_noise, Range::Closed(0.0, 5.0).Unit("m/s")},
      {"perturb.wheelbase_scale", &P::wheelbase_scale, Range::Closed(0.5, 2.0)},
      {"perturb.mass_scale", &P::mass_scale, Range::Closed(0.5, 3.0)},
      {"perturb.friction", &P::friction, Range::Closed(0.1, 1.5)},
      {"perturb.seed", &P::seed, Range::Any()},
  };
  return table;
}

std::string PerturbParams::CheckRules(double dt) const {
  return CheckWholeSteps("perturb.action_delay", action_delay, dt);
}

std::string PerturbParams::Validate(double dt) const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  return CheckRules(dt);
}

}  // namespace pf
