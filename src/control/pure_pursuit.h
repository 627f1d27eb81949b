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
  double k = 0.1;    // [s] look-ahead per m/s of speed (textbook 0.1)
  double lfc = 2.0;  // [m] constant look-ahead (textbook 2)
  SpeedControlParams speed;

  std::string Validate() const;
};

class PurePursuitController : public Controller {
 public:
  explicit PurePursuitController(const PurePursuitParams& p);
  std::string name() const override { return "pure_pursuit"; }
  void Reset(const PathFollowEnv&) override {}
  Action Act(const PathFollowEnv& env) override;

 private:
  PurePursuitParams p_;
};

}  // namespace pf
