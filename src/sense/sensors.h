// What the controllers measure (docs/robustness.md): the true state plus
// independent Gaussian noise on x, y (pose_noise), heading (heading_noise)
// and speed (speed_noise), drawn afresh every step from a generator seeded
// by the track seed and perturb.seed, so a run is reproducible and every
// controller sees the same noise on the same track. The steering angle is
// reported without noise and without the wheels' misalignment (an encoder
// on the steering column). cte, reward and metrics never use this estimate.
#pragma once

#include <cstdint>

#include "common/rng.h"
#include "sim/perturb.h"
#include "sim/vehicle.h"

namespace pf {

class Sensors {
 public:
  void Configure(const PerturbParams& p);
  // Seeds the noise for one episode.
  void Reset(std::uint64_t track_seed);
  VehicleState Measure(const VehicleState& truth);
  bool noisy() const { return noisy_; }

 private:
  double pose_sigma_ = 0.0, heading_sigma_ = 0.0, speed_sigma_ = 0.0;
  std::uint64_t seed_ = 0;
  bool noisy_ = false;
  Rng rng_;
};

}  // namespace pf
