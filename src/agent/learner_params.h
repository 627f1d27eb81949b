// The learner's hyperparameters (docs/algorithms.md), declared once: the
// settings shared by every algorithm, and each algorithm's own struct nested
// in them. The config registry (src/config/config.cc) maps the keys
// [agent] algorithm, [learner] (the shared ones; [ddpg] before TD3 and SAC shared them),
// [td3] and [sac] onto these fields and takes their ranges from the tables
// here (Ranges); Validate checks them.
//
// The networks' shape is not a hyperparameter here: NetworkShape is derived
// from `hidden`, `batch_norm` and the observation size (tests may give each
// layer its own width, so that a transposed weight cannot pass unnoticed).
#pragma once

#include <string>

#include "common/range_check.h"
#include "nn/networks.h"

namespace pf {

struct Td3Params {
  double policy_noise = 0.2;  // sigma of the target policy smoothing noise (Fujimoto et al.)
  double noise_clip = 0.5;    // the smoothing noise is clipped to [-this, this]
  int policy_delay = 2;       // critic steps per actor step and target update

  static const RangeTable<Td3Params>& Ranges();  // "td3.<key>"
};

struct SacParams {
  double alpha_init = 0.2;         // entropy temperature at the start
  bool autotune = true;            // learn alpha towards target_entropy (Haarnoja et al. 2018b)
  double target_entropy = -2.0;    // -action_dim, the usual choice
  double log_std_min = -5.0;       // the actor's log sigma is squashed into [min, max]
  double log_std_max = 2.0;

  static const RangeTable<SacParams>& Ranges();  // "sac.<key>"
};

struct LearnerParams {
  std::string algorithm = "ddpg";  // "ddpg" | "td3" | "sac" (agent/learner_registry.cc)
  int batch_size = 64;             // minibatch per update
  // 0.99 with critic_lr 1e-3 diverged (Q far above the largest possible
  // return); 0.98 with 3e-4 is stable and tracks better (docs/training.md).
  double gamma = 0.98;             // discount
  double tau = 0.005;              // Polyak rate rho: target <- (1 - rho) target + rho online
  double actor_lr = 1e-4;          // Adam learning rate of the actor in epoch 0
  double critic_lr = 3e-4;         // Adam learning rate of the critic(s) (and SAC's alpha) in epoch 0
  double critic_weight_decay = 0.0;  // L2 on the critics' parameters (torch Adam weight_decay)
  int hidden = 128;                // width of every hidden layer (paper: 128)
  bool batch_norm = true;          // BatchNorm in the actor (paper: on)
  Td3Params td3;
  SacParams sac;

  // Each field's range ("section.key"; td3's and sac's: their own Ranges).
  static const RangeTable<LearnerParams>& Ranges();
  // The rules between fields, their ranges aside: BatchNorm's batches of at
  // least 2, log_std_min < log_std_max.
  std::string CheckRules() const;
  // "" if valid (the ranges, td3's and sac's too, then the rules), else
  // "section.key = value: must be ..." for the first bad field.
  std::string Validate() const;
};

struct NetworkShape;
// `p` if it and `shape` are valid for building a learner (with BatchNorm in
// the shape, batches of >= 2); else throws pf::Error naming the field.
const LearnerParams& CheckedForLearner(const LearnerParams& p, const NetworkShape& shape);

// The widths of the networks a learner builds.
struct NetworkShape {
  int obs_dim = 77;           // observation size (docs/environment.md); the action size is 2
  int actor_hidden = 128;     // the actor's two trunk layers
  int actor_head_hidden = 128;  // each actor head's hidden layer
  int critic_hidden = 128;    // each critic's three hidden layers
  bool batch_norm = true;     // BatchNorm in the actor

  // Every width `p.hidden`, BatchNorm as `p.batch_norm`.
  static NetworkShape From(const LearnerParams& p, int obs_dim);
  std::string Validate() const;  // "" or "network.<field> ..."
  nn::ActorSettings actor_settings() const;
  nn::CriticSettings critic_settings() const;
};

}  // namespace pf
