#include "sim/perturb.h"

#include <cmath>
#include "common/io.h"

namespace pf {

int PerturbParams::DelaySteps(double dt) const {
  return static_cast<int>(std::lround(action_delay / dt));
}

std::string PerturbParams::Validate(double dt) const {
  auto bad = [](const char* key, double v, const char* why) {
    return std::string("perturb.") + key + " = " + FormatExact(v) + ": " + why;
  };
  if (!(action_delay >= 0.0 && action_delay <= 1.0)) return bad("action_delay", action_delay, "must be in [0, 1] s");
  if (std::abs(action_delay / dt - std::round(action_delay / dt)) > 1e-6)
    return bad("action_delay", action_delay, "must be a whole multiple of vehicle.dt");
  if (!(steer_lag >= 0.0 && steer_lag <= 5.0)) return bad("steer_lag", steer_lag, "must be in [0, 5] s");
  if (!(accel_lag >= 0.0 && accel_lag <= 5.0)) return bad("accel_lag", accel_lag, "must be in [0, 5] s");
  if (!(steer_bias_deg >= -10.0 && steer_bias_deg <= 10.0))
    return bad("steer_bias_deg", steer_bias_deg, "must be in [-10, 10] deg");
  if (!(pose_noise >= 0.0 && pose_noise <= 5.0)) return bad("pose_noise", pose_noise, "must be in [0, 5] m");
  if (!(heading_noise >= 0.0 && heading_noise <= 0.5))
    return bad("heading_noise", heading_noise, "must be in [0, 0.5] rad");
  if (!(speed_noise >= 0.0 && speed_noise <= 5.0)) return bad("speed_noise", speed_noise, "must be in [0, 5] m/s");
  if (!(wheelbase_scale >= 0.5 && wheelbase_scale <= 2.0))
    return bad("wheelbase_scale", wheelbase_scale, "must be in [0.5, 2]");
  if (!(mass_scale >= 0.5 && mass_scale <= 3.0)) return bad("mass_scale", mass_scale, "must be in [0.5, 3]");
  if (!(friction >= 0.1 && friction <= 1.5)) return bad("friction", friction, "must be in [0.1, 1.5]");
  return {};
}

}  // namespace pf
