// The runtime monitor ("shield", docs/safety.md): a Controller that lets a
// primary driver (usually a learned policy) act while its proposals look
// safe and hands control to a classical fallback (MPC or Stanley) when they
// do not.
//
// Every step the primary proposes an action and the monitor checks it, on
// nothing but the ControlInput (the estimated state, the path and the
// controller's nominal model — never the simulator):
//   non_finite           the action is NaN or infinite;
//   out_of_distribution  the observation lies outside what the policy saw in
//                        training (control/obs_stats.h): a feature beyond its
//                        training range widened by ood_margin, or a distance
//                        score above ood_distance x the largest training score;
//   predicted_cte / predicted_heading / predicted_stop
//                        a prediction on the nominal kinematic model over
//                        `horizon` seconds leaves the cte or heading-error
//                        envelope or comes to a standstill. The prediction
//                        holds the proposed action for hold_time seconds and
//                        then lets a classical controller (predict_with)
//                        drive the model: it asks whether the car can still
//                        be kept on the road after the proposal, not whether
//                        holding one action for a second follows a winding
//                        path (which no action does).
// Any raised trigger hands control to the fallback, which has been
// computing its actions all along (hot_standby) or is reset at the hand-over. The primary keeps
// proposing while the fallback drives, and control returns to it only after
// release_steps consecutive steps in which its proposal raises no trigger
// with the envelopes tightened to release_fraction and the car itself is
// inside those tightened envelopes (hysteresis: no chattering between the
// two drivers at the edge of the envelope). Each further hand-over of an
// episode multiplies the clean steps needed by release_backoff: a primary
// that keeps failing (garbage weights) loses control for good.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "control/obs_stats.h"
#include "control/controller.h"
#include "control/shield_params.h"

namespace pf {


// The result of checking one proposal.
struct ShieldAssessment {
  unsigned triggers = 0;               // ShieldTrigger bits
  double predicted_max_cte = 0.0;      // [m] over the prediction, the current state included
  double predicted_max_heading = 0.0;  // [rad] |heading error|, likewise
  double ood_distance = 0.0;           // distance score of the observation (0 without statistics)
  int ood_feature = -1;                // first feature outside its widened range, -1: none
};

// The checks alone; tests and the benchmark use it directly.
class ShieldMonitor {
 public:
  // Throws pf::Error if the params are invalid or predictor is missing.
  // `predictor` drives the prediction after the hold (p.predict_with; it
  // sees the predicted state and path, and the current observation, so it
  // must be a controller that does not read the observation). Without
  // statistics the out-of-distribution check is off.
  ShieldMonitor(const ShieldParams& p, std::optional<ObsStats> stats, std::unique_ptr<Controller> predictor);

  // Checks the proposal with the envelopes multiplied by envelope_scale
  // (1 to hand over, release_fraction to hand back).
  ShieldAssessment Assess(const ControlInput& in, const Action& proposed, double envelope_scale);

  const ShieldParams& params() const { return p_; }
  bool checks_distribution() const { return stats_.has_value() && p_.out_of_distribution; }

 private:
  ShieldParams p_;
  std::optional<ObsStats> stats_;
  std::unique_ptr<Controller> predictor_;
};

class ShieldController : public Controller {
 public:
  // Throws pf::Error if a driver is missing or the params are invalid.
  ShieldController(std::unique_ptr<Controller> primary, std::unique_ptr<Controller> fallback, ShieldMonitor monitor);

  std::string name() const override { return primary_->name() + "+shield"; }
  void Reset(const ControlInput& input) override;
  Action Act(const ControlInput& input) override;
  const Supervision* supervision() const override { return &last_; }
  std::string primary_name() const override { return primary_->name(); }
  std::string fallback_name() const override { return fallback_->name(); }

  const ShieldMonitor& monitor() const { return monitor_; }
  bool fallback_driving() const { return fallback_driving_; }
  const ShieldAssessment& last_assessment() const { return assessment_; }

 private:
  std::unique_ptr<Controller> primary_, fallback_;
  ShieldMonitor monitor_;
  bool fallback_driving_ = false;
  int clean_steps_ = 0;  // consecutive steps fit for the release
  int handovers_ = 0;    // this episode's, for the release's backoff
  Supervision last_;
  ShieldAssessment assessment_;
};

}  // namespace pf
