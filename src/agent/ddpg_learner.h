// The DDPG learner (docs/training.md): actor, critic, their target networks
// and the two Adam optimisers, and the training step.
//
// One Update (the "P64" benchmark is exactly this call):
//   1. sample a batch (s, a, r, s', d) uniformly from the replay buffer;
//   2. critic target  y = r + gamma (1 - d) Q_targ(s', mu_targ(s')), the
//      target actor in evaluation mode (running BatchNorm statistics);
//   3. critic step: minimise mean_batch (Q(s, a) - y)^2 with Adam;
//   4. actor step: minimise -mean_batch Q(s, mu(s)) (deterministic policy
//      gradient through the just-updated critic), the actor in training mode
//      (batch statistics; its running statistics are updated), Adam on the
//      actor only;
//   5. Polyak: theta_targ <- (1 - tau) theta_targ + tau theta for both target
//      networks, INCLUDING the BatchNorm running statistics. (A PyTorch soft
//      update over parameters() alone would leave the target actor's running
//      mean / var at their initial 0 / 1 forever while the target acts in
//      evaluation mode; averaging them like the weights keeps the target's
//      normalisation consistent with its weights.)
// Targets start as copies of the online networks.
//
// Observations are used as given (the learner applies no scaling of its own).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "agent/learner.h"
#include "agent/replay_buffer.h"
#include "common/rng.h"
#include "nn/adam.h"
#include "nn/networks.h"
#include "nn/tensor.h"

namespace pf {

// T is the arithmetic type of the networks (agent/learner.h).
template <typename T>
class DdpgLearnerT : public LearnerT<T> {
 public:
  // Throws pf::Error on invalid params or shape. Initialises the networks
  // from `seed` (actor then critic, each from its own stream derived by
  // SplitMix64).
  DdpgLearnerT(const LearnerParams& params, const NetworkShape& shape, std::uint64_t seed);

  // The online actor on one observation (obs_dim floats), running BatchNorm
  // statistics; writes 2 actions in [-1, 1]. Allocates nothing.
  void Act(const float* obs, float* action) override;

  // One training step on a batch sampled from `buffer` with `rng` (see the
  // top of this file). Allocates nothing. Throws pf::Error if the buffer is
  // empty or its dimensions differ.
  void Update(const ReplayBuffer& buffer, Rng& rng) override;
  // Steps 2-5 on a given batch (batch.size columns; >= 2 with BatchNorm).
  void UpdateOnBatch(const ReplayBatchT<T>& batch);

  void SetLearningRates(double actor_lr, double critic_lr) override;
  const LearnerStats& stats() const override { return stats_; }
  const LearnerParams& params() const { return p_; }
  const NetworkShape& shape() const { return shape_; }

  std::vector<NamedAdam<T>> Optimizers() override;  // "actor_adam", "critic_adam"

  // The online actor's tensors (float copies, state_dict names) for a policy
  // file; nn::Policy builds a standalone actor from them.
  std::vector<nn::Tensor> ActorTensors() const override;

  // Views of every state tensor, named "actor/fc1.weight",
  // "actor_target/...", "critic/...", "critic_target/...",
  // "actor_adam/exp_avg/...", "actor_adam/exp_avg_sq/...", "critic_adam/...".
  std::vector<nn::TensorView<T>> StateTensors() override;

  nn::Actor<T>& actor() { return actor_; }
  nn::Actor<T>& actor_target() { return actor_targ_; }
  nn::Critic<T>& critic() { return critic_; }
  nn::Critic<T>& critic_target() { return critic_targ_; }
  nn::Adam<T>& actor_adam() { return actor_adam_; }
  nn::Adam<T>& critic_adam() { return critic_adam_; }

 private:
  LearnerParams p_;
  NetworkShape shape_;
  nn::Actor<T> actor_, actor_targ_;
  nn::Critic<T> critic_, critic_targ_;
  nn::Adam<T> actor_adam_, critic_adam_;
  ReplayBatch sampled_;           // what the buffer fills (float)
  ReplayBatchT<T> batch_;         // the same in T (used only when T != float)
  nn::Mat<T> y_, dq_, act_obs_;   // [1, B] target and loss gradient; [obs_dim, 1]
  LearnerStats stats_;
};

using DdpgLearner = DdpgLearnerT<float>;

extern template class DdpgLearnerT<float>;
extern template class DdpgLearnerT<double>;

}  // namespace pf
