// Domain randomisation (docs/robustness.md): each training episode may drive
// in a world drawn from ranges around the configured one, so that the policy
// learns to cope with dead time, lags, misalignment, sensor noise and a car
// that differs from its nominal model. All ranges zero: every episode drives
// the configured world and the run is bit-identical to one without this.
#pragma once

#include <cstdint>
#include <string>

#include "common/range_check.h"
#include "common/rng.h"
#include "sim/perturb.h"

namespace pf {

struct RandomizeParams {
  double probability = 0.0;         // share of episodes with a drawn world (0: off)
  // Independent draws make worlds where everything is bad at once rare (all
  // four of the combined "realistic" condition's perturbations at or above
  // its levels: ~5 % of the episodes with the robust config's ranges). With
  // `joint` one severity u ~ U(0, 1) is drawn per episode and every value
  // from the upper part of its range, U(u / 2, u) of the way from its
  // nominal end to its far end, so the perturbations grow together.
  bool joint = false;
  // Each of these is drawn uniformly per episode, within the perturbation's
  // ranges (PerturbParams::Ranges).
  double action_delay_max = 0.0;    // [s] dead time ~ dt * U{0, 1, ..., this / dt}
  double steer_lag_max = 0.0;       // [s] ~ U(0, this)
  double accel_lag_max = 0.0;       // [s] ~ U(0, this)
  double steer_bias_deg_max = 0.0;  // [deg] ~ U(-this, this)
  double pose_noise_max = 0.0;      // [m] sigma ~ U(0, this)
  double heading_noise_max = 0.0;   // [rad] sigma ~ U(0, this)
  double speed_noise_max = 0.0;     // [m/s] sigma ~ U(0, this)
  double wheelbase_scale_min = 1.0, wheelbase_scale_max = 1.0;  // ~ U(min, max)
  double mass_scale_min = 1.0, mass_scale_max = 1.0;            // ~ U(min, max)
  double friction_min = 1.0, friction_max = 1.0;                // ~ U(min, max)
  // The validation that selects the policy drives worlds drawn the same way
  // (fixed per validation track), so the selected policy is the most robust
  // one, not the best in the configured world alone.
  bool validate = true;

  bool active() const { return probability > 0.0; }
  // The world of one episode: `base` with the drawn values (or `base` itself
  // with probability 1 - probability). `seed` identifies the episode.
  PerturbParams Draw(const PerturbParams& base, double dt, std::uint64_t seed) const;

  // Each field's range ("train.randomize.<key>").
  static const RangeTable<RandomizeParams>& Ranges();
  // The rules between fields, their ranges aside: the dead time in whole
  // steps of dt, each min <= its max.
  std::string CheckRules(double dt) const;
  // Empty if valid (the ranges, then the rules), else
  // "train.randomize.<key> = <value>: <why>".
  std::string Validate(double dt) const;
};

}  // namespace pf
