// Dead-time compensation for the model-based controllers: a controller that
// knows (a nominal value of) the dead time between its command and the
// wheels remembers the commands it sent that have not reached the car yet
// and predicts, with its own nominal model, where the car will be when the
// command it computes now takes effect (a Smith predictor in state form).
// It then acts on that predicted state. docs/robustness.md.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/range_check.h"
#include "control/observation.h"
#include "track/local_projection.h"

namespace pf {

// The nominal dead times a controller may predict through [s]: the range of
// every delay_compensation setting (stanley, mpc, policy).
inline Range DelayCompensationRange() { return Range::Closed(0.0, 1.0).Unit("s"); }

class DelayPredictor {
 public:
  // delay [s], rounded to whole steps of vp.dt; 0 turns the predictor off.
  void Configure(double delay, double dt) {
    steps_ = static_cast<int>(std::lround(delay / dt));
    pending_.assign(static_cast<std::size_t>(steps_), Action{0.0, 0.0});
    head_ = 0;
  }
  void Reset() {
    for (Action& a : pending_) a = Action{0.0, 0.0};
    head_ = 0;
  }
  bool active() const { return steps_ > 0; }
  int steps() const { return steps_; }

  // The state after the pending commands, oldest first, on the nominal model.
  VehicleState Predict(const VehicleState& estimate, const VehicleParams& vp) const {
    VehicleState s = estimate;
    for (int k = 0; k < steps_; ++k) {
      const Action& a = pending(k);
      s = StepVehicle(vp, s, a[0] * vp.max_steer(), a[1] * vp.max_accel);
    }
    return s;
  }
  // The k-th pending command, oldest first (k < steps()): pending(0) is the
  // one that acts during the current step.
  const Action& pending(int k) const { return pending_[(head_ + static_cast<std::size_t>(k)) % pending_.size()]; }
  // Records the command sent now (the newest pending one).
  void Record(const Action& sent) {
    if (steps_ == 0) return;
    pending_[head_] = sent;
    head_ = (head_ + 1) % pending_.size();
  }
  // Replaces the newest pending command (the one Record recorded last) by
  // the command actually sent.
  void ReplaceNewest(const Action& sent) {
    if (steps_ == 0) return;
    pending_[(head_ + pending_.size() - 1) % pending_.size()] = sent;
  }

 private:
  int steps_ = 0;
  std::vector<Action> pending_;  // ring: pending_[head_] is the oldest
  std::size_t head_ = 0;
};

// The projection of a predicted rear axle `ahead`, `steps` steps past the
// estimate's projection: searched forward from the estimate's segment.
inline Projection ProjectPredicted(const ControlInput& in, const VehicleState& ahead, int steps) {
  const LocalProjection lp = ProjectLocal(in.path, ahead.x, ahead.y, in.projection.segment,
                                          in.projection.s + std::abs(ahead.v) * in.vehicle.dt * steps + 5.0);
  Projection p;
  p.segment = std::min(lp.segment, in.path.segments() - 1);
  p.s = lp.s;
  p.cte = std::abs(lp.lateral);
  p.v_ref = in.path.VRefAt(lp.s);
  return p;
}

}  // namespace pf
