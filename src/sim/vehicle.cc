#include "sim/vehicle.h"

#include <algorithm>

namespace pf {

const RangeTable<VehicleParams>& VehicleParams::Ranges() {
  static const RangeTable<VehicleParams> table = {
      // A millisecond at least: finer steps only multiply the work (an
      // episode of a 400 m path would take millions of steps).
      {"vehicle.dt", &VehicleParams::dt, Range::Closed(1e-3, 1.0).Unit("s")},
      {"vehicle.wheelbase", &VehicleParams::wheelbase, Range::OpenLow(0.0, 20.0).Unit("m")},
      {"vehicle.max_steer_deg", &VehicleParams::max_steer_deg, Range::Open(0.0, 90.0).Unit("deg")},
      {"vehicle.max_steer_rate_deg", &VehicleParams::max_steer_rate_deg, Range::OpenLow(0.0, 1000.0).Unit("deg/s")},
      {"vehicle.max_accel", &VehicleParams::max_accel, Range::OpenLow(0.0, 100.0).Unit("m/s^2")},
      {"vehicle.model", &VehicleParams::model, Range::OneOf({"kinematic", "dynamic"})},
  };
  return table;
}

std::string VehicleParams::CheckRules() const { return model == "dynamic" ? dynamic.CheckRules(wheelbase) : ""; }

std::string VehicleParams::Validate() const {
  for (const std::string& err : {CheckRanges(*this, Ranges()), CheckRanges(dynamic, DynamicVehicleParams::Ranges())})
    if (!err.empty()) return err;
  return CheckRules();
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
