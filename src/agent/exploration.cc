#include "agent/exploration.h"

#include <algorithm>
#include <cmath>

namespace pf {

void Exploration::BeginEpisode(int episode, Rng& rng) {
  uniform_ = episode < p_.initial_explore_episodes;
  amplitude_ = std::pow(p_.noise_decay, static_cast<double>(episode));
  noise_.sigma = std::abs(rng.Normal()) * p_.noise_sigma_scale;
  noise_.amp = std::abs(rng.Normal()) * p_.noise_amp_scale;
  noise_.omega = std::abs(rng.Normal()) * p_.noise_omega_scale;
  for (double& phi : noise_.phi) phi = rng.Uniform(-M_PI, M_PI);
}

Action Exploration::UniformAction(Rng& rng) { return {rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0)}; }

Action Exploration::Explore(const Action& policy_action, double t, Rng& rng) const {
  if (uniform_) return UniformAction(rng);
  Action a;
  if (gaussian_) {
    for (int i = 0; i < kActionSize; ++i)
      a[i] = std::clamp(policy_action[i] + p_.gaussian_sigma * rng.Normal(), -1.0, 1.0);
    return a;
  }
  for (int i = 0; i < kActionSize; ++i) {
    const double mean = noise_.amp * std::sin(noise_.omega * t + noise_.phi[i]);
    const double eps = mean + noise_.sigma * rng.Normal();
    a[i] = std::clamp(policy_action[i] + amplitude_ * eps, -1.0, 1.0);
  }
  return a;
}

}  // namespace pf
