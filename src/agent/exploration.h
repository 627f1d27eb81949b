// Exploration (docs/training.md): an initial phase of uniform random actions,
// then sinusoidal noise (Kamran et al. 2019) whose parameters are drawn once
// per episode, scaled by an amplitude multiplier that starts at 1 and is
// multiplied by noise_decay after every episode (counted from the first
// episode of the run, the paper's literal reading).
//
// Per episode: sigma ~ |N(0, s_sigma^2)|, A ~ |N(0, s_A^2)|,
// omega ~ |N(0, s_omega^2)|, phi_steer, phi_accel ~ U(-pi, pi). At time t the
// noise on action i is  m * (A sin(omega t + phi_i) + sigma z),  z ~ N(0, 1),
// and the executed action is clip(mu(s) + noise, -1, 1).
// With train.exploration = "gaussian" the noise is instead gaussian_sigma z
// per step and action (the TD3 paper's), without the amplitude multiplier.
#pragma once

#include "agent/train_params.h"
#include "common/rng.h"
#include "env/env.h"

namespace pf {

struct EpisodeNoise {
  double sigma = 0.0, amp = 0.0, omega = 0.0;
  double phi[kActionSize] = {0.0, 0.0};
};

class Exploration {
 public:
  explicit Exploration(const TrainParams& p) : p_(p), gaussian_(p.exploration == "gaussian") {}

  // Begins episode `episode` (0-based): picks the phase and draws the
  // episode's noise parameters from `rng`.
  void BeginEpisode(int episode, Rng& rng);

  // True while actions are drawn uniformly instead of from the policy.
  bool uniform_phase() const { return uniform_; }
  // The amplitude multiplier m of the current episode: noise_decay^episode.
  double amplitude() const { return amplitude_; }
  const EpisodeNoise& noise() const { return noise_; }

  // The executed action at time t [s] given the policy's action: uniform in
  // the uniform phase, else with train.exploration's noise.
  Action Explore(const Action& policy_action, double t, Rng& rng) const;
  // A uniform random action in [-1, 1]^2.
  static Action UniformAction(Rng& rng);

 private:
  TrainParams p_;
  bool gaussian_;  // train.exploration = "gaussian"
  bool uniform_ = true;
  double amplitude_ = 1.0;
  EpisodeNoise noise_;
};

}  // namespace pf
