#include "sense/sensors.h"

namespace pf {

void Sensors::Configure(const PerturbParams& p) {
  pose_sigma_ = p.pose_noise;
  heading_sigma_ = p.heading_noise;
  speed_sigma_ = p.speed_noise;
  seed_ = p.seed;
  noisy_ = p.HasNoise();
}

void Sensors::Reset(std::uint64_t track_seed) {
  // Mixing with SplitMix64 keeps the noise of (track, seed) pairs unrelated
  // to the track's own path generator, which is seeded by the track seed.
  std::uint64_t x = track_seed ^ 0x6a09e667f3bcc909ULL;
  const std::uint64_t a = Rng::SplitMix64(x);
  std::uint64_t y = seed_ + a;
  rng_.Seed(Rng::SplitMix64(y));
}

VehicleState Sensors::Measure(const VehicleState& truth) {
  if (!noisy_) return truth;
  VehicleState est = truth;
  est.x += pose_sigma_ * rng_.Normal();
  est.y += pose_sigma_ * rng_.Normal();
  est.theta += heading_sigma_ * rng_.Normal();
  est.v += speed_sigma_ * rng_.Normal();
  return est;
}

}  // namespace pf
