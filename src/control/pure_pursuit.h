// Pure pursuit steering (Coulter 1992) with the shared speed controller.
// The look-ahead point is on the path at arc length s + ld ahead of the
// rear axle's projection, with ld = k * v + lfc; the steering angle that puts
// the rear axle on a circle through that point is
//   delta = atan2(2 L sin(alpha), ld),
// alpha being the angle between the heading and the look-ahead point.
#pragma once

#include <string>

#include "control/controller.h"
#include "control/speed_control.h"

namespace pf {

struct PurePursuitParams {
  // Tuned on training seeds 0..99, checked on 100..399 (docs/controllers.md,
  // scripts/tune_controllers.sh): the textbook k = 0.1 s, lfc = 2 m leaves
  // 93 % of the training tracks, whose 6-9 m curves at 12-20 m/s need the
  // look-ahead to grow faster with speed.
  double k = 0.5;    // [s] look-ahead per m/s of speed (textbook 0.1)
  double lfc = 0.5;  // [m] constant look-ahead (textbook 2)
  // Shared speed controller: no preview, the reference's acceleration fed
  // forward exactly (|dv| 0.14 -> 0.002 m/s on the training tracks).
  SpeedControlParams speed{2.0, 0.0, 1.0};

  // Each field's range ("pure_pursuit.<key>"; the speed controller's: its own).
  static const RangeTable<PurePursuitParams>& Ranges();
  // "" if every field is in its range, else "pure_pursuit.<key> = <value>: <why>".
  std::string Validate() const;
};

class PurePursuitController : public Controller {
 public:
  explicit PurePursuitController(const PurePursuitParams& p);
  std::string name() const override { return "pure_pursuit"; }
  void Reset(const ControlInput&) override {}
  Action Act(const ControlInput& input) override;

 private:
  PurePursuitParams p_;
};

}  // namespace pf
