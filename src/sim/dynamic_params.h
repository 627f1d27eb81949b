// The parameters of the dynamic single-track model (sim/dynamic_bicycle.h),
// apart from the model so that VehicleParams can hold them.
#pragma once

#include <string>

#include "common/range_check.h"

namespace pf {

// A mid-size passenger car. Mass, yaw inertia, CG position and cornering
// stiffness are the sedan of R. Rajamani, "Vehicle Dynamics and Control",
// 2nd ed., Springer 2012, ch. 3 (lateral vehicle dynamics): m = 1573 kg,
// Iz = 2873 kg m^2, lf = 1.1 m, lr = 1.58 m, C_alpha = 80000 N/rad per TIRE
// front and rear (his equations carry 2 C_alpha per axle). Here the wheelbase
// comes from VehicleParams (2.7 m), so lr = 2.7 - 1.1 = 1.6 m instead of
// 1.58 m, and the stiffness is per AXLE (2 x 80000). With lf < lr and equal
// axle stiffness the car understeers: K_us = m/L (lr/Cf - lf/Cr)
// = 1.8e-3 rad/(m/s^2), about 0.1 deg per m/s^2 of lateral acceleration.
struct DynamicVehicleParams {
  double mass = 1573.0;                       // [kg] Rajamani ch. 3
  double yaw_inertia = 2873.0;                // [kg m^2] Rajamani ch. 3
  double cg_to_front = 1.1;                   // [m] CG to front axle (Rajamani ch. 3); CG to rear = wheelbase - this
  double cornering_stiffness_front = 160000.0;  // [N/rad] per axle: 2 tires x 80000 (Rajamani ch. 3)
  double cornering_stiffness_rear = 160000.0;   // [N/rad] per axle: 2 tires x 80000 (Rajamani ch. 3)
  // Below blend_speed_low the slip angles are ill-conditioned (they divide by
  // the speed) and the tires barely slip, so the kinematic model is used;
  // above blend_speed_high the dynamic one; in between the two one-step maps
  // are blended linearly in the speed. Chosen below the lowest generated
  // path speed (3 m/s) so that path following runs on the dynamic model.
  double blend_speed_low = 1.5;   // [m/s]
  double blend_speed_high = 3.0;  // [m/s]

  // Each field's range ("vehicle.<key>").
  static const RangeTable<DynamicVehicleParams>& Ranges();
  // The rules between fields, their ranges aside: blend_speed_high above
  // blend_speed_low, and the CG between the axles of a car of this
  // wheelbase [m].
  std::string CheckRules(double wheelbase) const;
  // "" if valid, else "vehicle.<key> = <value>: must be in [..]": the
  // ranges and the blend speeds' order.
  std::string Validate() const;
  // Validate() plus the CG between the axles of a car of this wheelbase [m].
  std::string Validate(double wheelbase) const;
};

}  // namespace pf
