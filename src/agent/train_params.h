// Settings of a training run (docs/training.md): the schedule, the
// exploration, the learner's hyperparameters and the agent's fixed
// observation scaling. Defaults are the paper's where it gives them; the
// values it leaves open are chosen by measurement (docs/training.md).
#pragma once

#include <cstdint>
#include <string>

#include "agent/learner_params.h"
#include "agent/randomize.h"
#include "agent/residual.h"
#include "common/range_check.h"

namespace pf {

struct TrainParams {
  // --- schedule -----------------------------------------------------------
  std::uint64_t seed = 1;          // run seed: networks, episode paths, noise
  int epochs = 10;                 // paper: 10 epochs ...
  int episodes_per_epoch = 500;    // ... of 500 episodes
  int checkpoint_every = 100;      // episodes between atomic checkpoints (0: only at the end)

  // --- exploration --------------------------------------------------------
  int initial_explore_episodes = 1000;  // actions ~ U(-1, 1)^2 for these first episodes (paper: ~1000)
  double noise_sigma_scale = 0.05;      // sigma ~ |N(0, this^2)| per episode
  double noise_amp_scale = 0.3;         // A ~ |N(0, this^2)| per episode
  double noise_omega_scale = 1.0;       // omega ~ |N(0, this^2)| per episode [rad/s]
  double noise_decay = 0.9996;          // noise amplitude multiplier, x this after every episode
  // The noise added to a deterministic policy (ddpg, td3; sac samples its
  // own): "sinusoidal" (the paper's, above) or "gaussian" (a = clip(mu(s) +
  // N(0, gaussian_sigma^2)), independent per step, as in the TD3 paper).
  std::string exploration = "sinusoidal";
  double gaussian_sigma = 0.1;

  // --- policy selection ---------------------------------------------------
  // DDPG's policy keeps moving until the last episode, so the last weights
  // are one sample from a wandering sequence. Every validate_every episodes
  // after the uniform phase (and after the last episode) the noise-free
  // policy drives validation_tracks tracks with seeds kValidationSeedBase,
  // kValidationSeedBase + 1, ... (trainer.h: neither training nor test
  // tracks) and is scored by the tracks it completes, then select_metric.
  int validate_every = 50;            // episodes between validations (0: none)
  int validation_tracks = 100;        // tracks per validation (about 0.2 s for 100)
  // Second key of the score, after the number of completed tracks:
  //   "reward": the mean reward per step (the agent's own objective);
  //   "table1": the mean of the Table I average row, each column relative
  //             to the paper's: avg cte / 0.115 + avg max cte / 0.39 +
  //             avg |dv| / 0.596 + avg max |dv| / 2.142, over 4 (lower wins).
  std::string select_metric = "reward";
  bool keep_validated_policies = false;  // also write policies/episode_NNNNNN.safetensors per validation
  bool tensorboard = false;              // also write TensorBoard event files into RUN/tensorboard
  // Which weights become policy.safetensors: "best" (the best-scoring
  // validation) or "last" (the weights after the last episode). Both are
  // saved either way (policy_best / policy_last.safetensors).
  std::string select_policy = "best";

  // --- domain randomisation ([train.randomize]) ---------------------------
  RandomizeParams randomize;

  // --- learner ------------------------------------------------------------
  // The algorithm and its hyperparameters ([agent], [learner], [td3], [sac]).
  LearnerParams learner;
  // Residual learning on a classical base ([agent] residual_*; agent/residual.h).
  ResidualParams residual;
  int replay_capacity = 100000;    // transitions (paper: 100,000)
  int learning_starts = 1000;      // transitions in the buffer before updates start
  // One gradient step per 2 environment steps: on seed 1 the same quality
  // as one per step, in half the time (8 vs 15 min; docs/training.md).
  int update_every = 2;            // environment steps between rounds of updates
  int updates_per_step = 1;        // gradient steps per round (per update_every env steps)
  double lr_decay = 0.7;           // both rates x this at every new epoch (per-epoch step schedule)
  // The epoch where the per-epoch schedule starts: the rates of epoch e are
  // lr * lr_decay^max(0, e - lr_decay_start_epoch), so epochs 0 .. this one
  // run at the initial rates. 0 would decay from the
  // first epoch and spend the highest rates on the uniform phase's few,
  // short episodes (18k of 1.5M steps); 2 starts the schedule where the
  // policy starts to drive (episode 1000); it halves the speed error
  // (docs/training.md has the comparison over seeds).
  int lr_decay_start_epoch = 2;
  // What the critic's target bootstraps from on the step that reaches the
  // path's end (a truncation, so it bootstraps either way):
  //   "next": the observation after that step (the literal reading);
  //           all 25 waypoints then repeat the last one, behind the car, a
  //           state the critic is never trained on, so its value there is
  //           pure extrapolation;
  //   "last": the observation before that step, the last one the critic is
  //           trained on (the path treated as going on like its last metres).
  // docs/training.md has the comparison.
  // Default "last": with "next" seed 2 failed 8 of the 10 test tracks in
  // their last metres, with "last" it finished all ten.
  std::string end_bootstrap = "last";

  // --- observation scaling (fixed, part of the policy file) ---------------
  double obs_scale_position = 0.1;  // waypoint x', y' [m] multiplied by this
  double obs_scale_speed = 0.2;     // v - v_ref_i [m/s] multiplied by this
  double obs_scale_v = 0.05;        // v [m/s] multiplied by this
  // delta is divided by vehicle.max_steer (so it lies in [-1, 1])

  // Each field's range ("section.key"; the learner's: LearnerParams::Ranges,
  // the randomisation's: RandomizeParams::Ranges).
  static const RangeTable<TrainParams>& Ranges();
  // The rules between fields, their ranges aside (the learner's:
  // LearnerParams::CheckRules): "best" needs validations, the buffer and its
  // warm-up hold a batch.
  std::string CheckRules() const;
  // "" if valid: the ranges, the learner's Validate, then the rules. The
  // randomisation needs vehicle.dt: Config::Validate checks it.
  std::string Validate() const;
};

}  // namespace pf
