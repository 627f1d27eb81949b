// What a supervising controller (control/shield.h) reports about each step:
// which of its drivers acted and which checks the primary driver's proposal
// failed. The evaluation harness reads it through Controller::supervision()
// and writes it to the track logs and results (docs/safety.md); controllers
// that drive alone report nothing.
#pragma once

#include <array>

namespace pf {

// The checks of the runtime monitor, as bits of Supervision::triggers.
enum ShieldTrigger : unsigned {
  kTriggerNonFinite = 1u << 0,          // the proposed action is NaN or infinite
  kTriggerOutOfDistribution = 1u << 1,  // the observation is unlike the policy's training observations
  kTriggerPredictedCte = 1u << 2,       // the nominal-model prediction leaves the cte envelope
  kTriggerPredictedHeading = 1u << 3,   // ... or the heading-error envelope
  kTriggerPredictedStop = 1u << 4,      // ... or comes to a standstill (an episode-ending failure)
};
constexpr int kNumShieldTriggers = 5;

// Names of the triggers in bit order, as they appear in logs and results.
constexpr std::array<const char*, kNumShieldTriggers> kShieldTriggerNames = {
    "non_finite", "out_of_distribution", "predicted_cte", "predicted_heading", "predicted_stop"};

struct Supervision {
  bool fallback_acted = false;  // the fallback's action was sent in this step
  bool handed_over = false;     // control passed from the primary to the fallback in this step
  unsigned triggers = 0;        // ShieldTrigger bits raised by the primary's proposal in this step
};

}  // namespace pf
