#include "agent/randomize.h"

#include <cmath>
#include "common/io.h"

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

std::string RandomizeParams::Validate(double dt) const {
  auto bad = [](const char* key, double v, const char* why) {
    return std::string("train.randomize.") + key + " = " + FormatExact(v) + ": " + why;
  };
  if (!(probability >= 0.0 && probability <= 1.0)) return bad("probability", probability, "must be in [0, 1]");
  if (!(action_delay_max >= 0.0 && action_delay_max <= 1.0))
    return bad("action_delay_max", action_delay_max, "must be in [0, 1] s");
  if (std::abs(action_delay_max / dt - std::round(action_delay_max / dt)) > 1e-6)
    return bad("action_delay_max", action_delay_max, "must be a whole multiple of vehicle.dt");
  if (!(steer_lag_max >= 0.0 && steer_lag_max <= 5.0)) return bad("steer_lag_max", steer_lag_max, "must be in [0, 5] s");
  if (!(accel_lag_max >= 0.0 && accel_lag_max <= 5.0)) return bad("accel_lag_max", accel_lag_max, "must be in [0, 5] s");
  if (!(steer_bias_deg_max >= 0.0 && steer_bias_deg_max <= 10.0))
    return bad("steer_bias_deg_max", steer_bias_deg_max, "must be in [0, 10] deg");
  if (!(pose_noise_max >= 0.0 && pose_noise_max <= 5.0)) return bad("pose_noise_max", pose_noise_max, "must be in [0, 5] m");
  if (!(heading_noise_max >= 0.0 && heading_noise_max <= 0.5))
    return bad("heading_noise_max", heading_noise_max, "must be in [0, 0.5] rad");
  if (!(speed_noise_max >= 0.0 && speed_noise_max <= 5.0))
    return bad("speed_noise_max", speed_noise_max, "must be in [0, 5] m/s");
  const struct { const char* lo_key; double lo; const char* hi_key; double hi; double min, max; } ranges[] = {
      {"wheelbase_scale_min", wheelbase_scale_min, "wheelbase_scale_max", wheelbase_scale_max, 0.5, 2.0},
      {"mass_scale_min", mass_scale_min, "mass_scale_max", mass_scale_max, 0.5, 3.0},
      {"friction_min", friction_min, "friction_max", friction_max, 0.1, 1.5}};
  for (const auto& r : ranges) {
    if (!(r.lo >= r.min && r.lo <= r.max)) return bad(r.lo_key, r.lo, "out of the perturbation's range");
    if (!(r.hi >= r.lo && r.hi <= r.max)) return bad(r.hi_key, r.hi, "must be in [min, the perturbation's maximum]");
  }
  return {};
}

}  // namespace pf
