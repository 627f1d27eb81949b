#include "agent/randomize.h"

#include <cmath>

namespace pf {

PerturbParams RandomizeParams::Draw(const PerturbParams& base, double dt, std::uint64_t seed) const {
  if (!active()) return base;
  // Its own stream (not the run's exploration or replay generators), so
  // enabling randomisation changes nothing else of the run's randomness.
  std::uint64_t x = seed ^ 0xbb67ae8584caa73bULL;
  Rng rng(Rng::SplitMix64(x));
  if (!(rng.Uniform01() < probability)) return base;
  PerturbParams p = base;
  // A fraction of the way through a range: U(0, 1), or U(u/2, u) when joint.
  const double severity = joint ? rng.Uniform01() : 1.0;
  auto fraction = [&] { return joint ? rng.Uniform(0.5 * severity, severity) : rng.Uniform01(); };
  const auto max_delay_steps = static_cast<std::uint64_t>(std::floor(action_delay_max / dt + 1e-9));
  p.action_delay = joint ? dt * std::round(fraction() * static_cast<double>(max_delay_steps))
                         : dt * static_cast<double>(rng.Below(max_delay_steps + 1));
  p.steer_lag = fraction() * steer_lag_max;
  p.accel_lag = fraction() * accel_lag_max;
  if (joint) {
    const double sign = rng.Uniform01() < 0.5 ? -1.0 : 1.0;
    p.steer_bias_deg = sign * fraction() * steer_bias_deg_max;
  } else {
    p.steer_bias_deg = rng.Uniform(-steer_bias_deg_max, steer_bias_deg_max);
  }
  p.pose_noise = fraction() * pose_noise_max;
  p.heading_noise = fraction() * heading_noise_max;
  p.speed_noise = fraction() * speed_noise_max;
  // Scales: the far end is the one farther from 1.
  auto scale = [&](double lo, double hi) {
    const double f = fraction();
    if (!joint) return lo + (hi - lo) * f;
    return std::abs(hi - 1.0) >= std::abs(lo - 1.0) ? 1.0 + (hi - 1.0) * f : 1.0 + (lo - 1.0) * f;
  };
  p.wheelbase_scale = scale(wheelbase_scale_min, wheelbase_scale_max);
  p.mass_scale = scale(mass_scale_min, mass_scale_max);
  p.friction = scale(friction_min, friction_max);
  return p;
}

const RangeTable<RandomizeParams>& RandomizeParams::Ranges() {
  // Every value drawn is one the perturbation allows.
  using P = RandomizeParams;
  using W = PerturbParams;
  const RangeTable<W>& world = W::Ranges();
  static const RangeTable<P> table = {
      {"train.randomize.probability", &P::probability, Range::Closed(0.0, 1.0)},
      {"train.randomize.joint", &P::joint, Range::Any()},
      {"train.randomize.action_delay_max", &P::action_delay_max, RangeOf(world, &W::action_delay)},
      {"train.randomize.steer_lag_max", &P::steer_lag_max, RangeOf(world, &W::steer_lag)},
      {"train.randomize.accel_lag_max", &P::accel_lag_max, RangeOf(world, &W::accel_lag)},
      {"train.randomize.steer_bias_deg_max", &P::steer_bias_deg_max,
       Range::Closed(0.0, RangeOf(world, &W::steer_bias_deg).hi().value).Unit("deg")},
      {"train.randomize.pose_noise_max", &P::pose_noise_max, RangeOf(world, &W::pose_noise)},
      {"train.randomize.heading_noise_max", &P::heading_noise_max, RangeOf(world, &W::heading_noise)},
      {"train.randomize.speed_noise_max", &P::speed_noise_max, RangeOf(world, &W::speed_noise)},
      {"train.randomize.wheelbase_scale_min", &P::wheelbase_scale_min, RangeOf(world, &W::wheelbase_scale)},
      {"train.randomize.wheelbase_scale_max", &P::wheelbase_scale_max, RangeOf(world, &W::wheelbase_scale)},
      {"train.randomize.mass_scale_min", &P::mass_scale_min, RangeOf(world, &W::mass_scale)},
      {"train.randomize.mass_scale_max", &P::mass_scale_max, RangeOf(world, &W::mass_scale)},
      {"train.randomize.friction_min", &P::friction_min, RangeOf(world, &W::friction)},
      {"train.randomize.friction_max", &P::friction_max, RangeOf(world, &W::friction)},
      {"train.randomize.validate", &P::validate, Range::Any()},
  };
  return table;
}

std::string RandomizeParams::CheckRules(double dt) const {
  if (std::string err = CheckWholeSteps("train.randomize.action_delay_max", action_delay_max, dt); !err.empty())
    return err;
  const struct { const char* lo_key; double lo; const char* hi_key; double hi; } pairs[] = {
      {"wheelbase_scale_min", wheelbase_scale_min, "wheelbase_scale_max", wheelbase_scale_max},
      {"mass_scale_min", mass_scale_min, "mass_scale_max", mass_scale_max},
      {"friction_min", friction_min, "friction_max", friction_max}};
  for (const auto& p : pairs)
    if (!(p.hi >= p.lo))
      return ValueError(std::string("train.randomize.") + p.hi_key, p.hi,
                        std::string("must be >= train.randomize.") + p.lo_key);
  return {};
}

std::string RandomizeParams::Validate(double dt) const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  return CheckRules(dt);
}

}  // namespace pf
