#include "sim/vehicle.h"

#include <algorithm>
#include "common/io.h"

namespace pf {

std::string VehicleParams::Validate() const {
  auto bad = [](const char* field, double v, const char* why) {
    return std::string("vehicle.") + field + " = " + FormatExact(v) + ": " + why;
  };
  // A millisecond at least: finer steps only multiply the work (an episode
  // of a 400 m path would take millions of steps).
  if (!(dt >= 1e-3 && dt <= 1.0)) return bad("dt", dt, "must be in [0.001, 1] s");
  if (!(wheelbase > 0.0 && wheelbase <= 20.0)) return bad("wheelbase", wheelbase, "must be in (0, 20] m");
  if (!(max_steer_deg > 0.0 && max_steer_deg < 90.0))
    return bad("max_steer_deg", max_steer_deg, "must be in (0, 90) deg");
  if (!(max_steer_rate_deg > 0.0 && max_steer_rate_deg <= 1000.0))
    return bad("max_steer_rate_deg", max_steer_rate_deg, "must be in (0, 1000] deg/s");
  if (!(max_accel > 0.0 && max_accel <= 100.0)) return bad("max_accel", max_accel, "must be in (0, 100] m/s^2");
  if (model != "kinematic" && model != "dynamic")
    return "vehicle.model = \"" + model + "\": must be \"kinematic\" or \"dynamic\"";
  if (model == "dynamic") return dynamic.Validate(wheelbase);
  return {};
}

VehicleState StepVehicle(const VehicleParams& p, const VehicleState& s, double delta_req,
                         double a_req) {
  const double max_rate = p.max_steer_rate();
  const double max_steer = p.max_steer();
  const double rate = std::clamp((delta_req - s.delta) / p.dt, -max_rate, max_rate);
  const double a = std::clamp(a_req, -p.max_accel, p.max_accel);
  VehicleState n;
  n.x = s.x + s.v * std::cos(s.theta) * p.dt;
  n.y = s.y + s.v * std::sin(s.theta) * p.dt;
  n.theta = s.theta + s.v * std::tan(s.delta) / p.wheelbase * p.dt;
  n.v = s.v + a * p.dt;
  n.delta = std::clamp(s.delta + rate * p.dt, -max_steer, max_steer);
  return n;
}

}  // namespace pf
