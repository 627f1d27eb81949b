// The TD3 learner (Fujimoto et al. 2018; docs/algorithms.md): DDPG's actor
// and critic with three changes, each against the critic's overestimation:
//   1. twin critics Q1, Q2 (each with a target), the target taking the
//      smaller:  y = r + gamma (1 - d) min_i Q_i,targ(s', a'),
//   2. target policy smoothing:  a' = clip(mu_targ(s') + clip(sigma_p z,
//      -c, c), -1, 1),  z ~ N(0, 1) per sample and action dimension,
//   3. delayed updates: the actor (minimising -mean Q1(s, mu(s))) and all
//      three targets (Polyak, BatchNorm statistics included, as DDPG's)
//      step only on every policy_delay-th update.
// Both critics minimise mean (Q_i(s, a) - y)^2, each with its own Adam (one
// Adam over both would be the same: Adam is element-wise). The target actor
// and both target critics are forward-only; the target actor and the acting
// actor use the running BatchNorm statistics, the actor step the batch's.
#pragma once

#include <cstdint>
#include <vector>

#include "agent/learner.h"
#include "agent/replay_buffer.h"
#include "common/rng.h"
#include "nn/adam.h"
#include "nn/networks.h"
#include "nn/tensor.h"

namespace pf {

template <typename T>
class Td3LearnerT : public LearnerT<T> {
 public:
  // Initialises the actor, critic 1 and critic 2 from streams derived from
  // `seed` by SplitMix64 (in that order); targets start as copies.
  Td3LearnerT(const LearnerParams& params, const NetworkShape& shape, std::uint64_t seed);

  void Act(const float* obs, float* action) override;
  // Samples a batch with `rng`, then draws the smoothing noise z from it.
  void Update(const ReplayBuffer& buffer, Rng& rng) override;
  // The step on a given batch with the given standard-normal noise z
  // ([2, >= batch.size]; scaled by td3.policy_noise and clipped here).
  void UpdateOnBatch(const ReplayBatchT<T>& batch, const nn::Mat<T>& z);
  void SetLearningRates(double actor_lr, double critic_lr) override;
  const LearnerStats& stats() const override { return stats_; }
  std::vector<NamedAdam<T>> Optimizers() override;
  std::vector<nn::Tensor> ActorTensors() const override;
  // "actor/", "actor_target/", "critic1/", "critic1_target/", "critic2/",
  // "critic2_target/", then "<actor|critic1|critic2>_adam/exp_avg[_sq]/".
  std::vector<nn::TensorView<T>> StateTensors() override;

  std::int64_t updates() const { return critic1_adam_.step_count(); }

 private:
  LearnerParams p_;
  NetworkShape shape_;
  nn::Actor<T> actor_, actor_targ_;
  nn::Critic<T> critic1_, critic1_targ_, critic2_, critic2_targ_;
  nn::Adam<T> actor_adam_, critic1_adam_, critic2_adam_;
  ReplayBatch sampled_;
  ReplayBatchT<T> batch_;
  nn::Mat<T> y_, dq_, z_, a_next_, act_obs_;
  LearnerStats stats_;
};

using Td3Learner = Td3LearnerT<float>;

extern template class Td3LearnerT<float>;
extern template class Td3LearnerT<double>;

}  // namespace pf
