// Longitudinal control shared by the classical controllers: a proportional
// controller on the speed error with a feed-forward of the reference's own
// acceleration, looking a little ahead along the path because the car needs
// time to change speed.
#pragma once

#include <string>

#include "common/range_check.h"
#include "control/observation.h"

namespace pf {

struct SpeedControlParams {
  double kp = 1.0;           // [1/s] acceleration per m/s of speed error
  double preview_time = 0.3; // [s] v_ref is read at s + v * preview_time
  double feedforward = 1.0;  // weight of the reference's acceleration (dv_ref/ds * v)

  // Each field's range, by key ("speed_kp") after the section of the
  // controller that holds it.
  static const RangeTable<SpeedControlParams>& Ranges();
  // "" if every field is in its range, else "<section>.<key> = <value>: <why>".
  std::string Validate(const std::string& section) const;
};

// Normalised acceleration command a[1] in [-1, 1].
double SpeedCommand(const SpeedControlParams& p, const ControlInput& in);

}  // namespace pf
