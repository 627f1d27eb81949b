// The SAC learner (Haarnoja et al. 2018, the version with the learned
// temperature; docs/algorithms.md). The actor is the paper's network with a
// Gaussian head (nn::ActorSettings::gaussian) squashed by tanh
// (nn/squashed_gaussian.h); twin critics with forward-only targets, no
// target actor. One Update:
//   1. a' ~ pi(s') (the actor with running BatchNorm statistics, noise eps'),
//      y = r + gamma (1 - d) (min_i Q_i,targ(s', a') - alpha log pi(a'|s'));
//   2. each critic minimises mean (Q_i(s, a) - y)^2 (its own Adam);
//   3. the actor (batch statistics) minimises mean(alpha log pi(a~|s) -
//      min_i Q_i(s, a~)), a~ ~ pi(s) with noise eps, through the
//      just-updated critics;
//   4. with sac.autotune, log alpha minimises -log alpha mean(log pi(a~|s) +
//      target_entropy) (Adam at the critics' learning rate);
//   5. Polyak on both target critics.
// alpha = exp(log alpha) in every step. Acting deterministically (the
// deployed policy) is tanh(mean); exploring samples the policy.
#pragma once

#include <cstdint>
#include <vector>

#include "agent/learner.h"
#include "agent/replay_buffer.h"
#include "common/rng.h"
#include "nn/adam.h"
#include "nn/networks.h"
#include "nn/squashed_gaussian.h"
#include "nn/tensor.h"

namespace pf {

template <typename T>
class SacLearnerT : public LearnerT<T> {
 public:
  // Initialises the actor, critic 1 and critic 2 from streams derived from
  // `seed` by SplitMix64 (in that order); targets start as copies.
  SacLearnerT(const LearnerParams& params, const NetworkShape& shape, std::uint64_t seed);

  void Act(const float* obs, float* action) override;
  bool SamplesItsOwnExploration() const override { return true; }
  void ActExploring(const float* obs, Rng& rng, float* action) override;
  // Samples a batch with `rng`, then draws eps' and eps from it.
  void Update(const ReplayBuffer& buffer, Rng& rng) override;
  // The step on a given batch with given standard-normal noise for the next
  // action (eps_next) and the actor's sample (eps), each [2, >= batch.size].
  void UpdateOnBatch(const ReplayBatchT<T>& batch, const nn::Mat<T>& eps_next, const nn::Mat<T>& eps);
  void SetLearningRates(double actor_lr, double critic_lr) override;
  const LearnerStats& stats() const override { return stats_; }
  std::vector<NamedAdam<T>> Optimizers() override;
  // The mean heads only: a deterministic actor acting tanh(mean).
  std::vector<nn::Tensor> ActorTensors() const override;
  // "actor/", "critic1/", "critic1_target/", "critic2/", "critic2_target/",
  // "log_alpha", then "<actor|critic1|critic2|alpha>_adam/exp_avg[_sq]/".
  std::vector<nn::TensorView<T>> StateTensors() override;

  double alpha() const { return std::exp(static_cast<double>(log_alpha_(0))); }

 private:
  void ActorForwardEval(const float* obs);

  LearnerParams p_;
  NetworkShape shape_;
  nn::Actor<T> actor_;
  nn::Critic<T> critic1_, critic1_targ_, critic2_, critic2_targ_;
  nn::SquashedGaussian<T> head_, act_head_;
  nn::Vec<T> log_alpha_, log_alpha_grad_;
  nn::Adam<T> actor_adam_, critic1_adam_, critic2_adam_, alpha_adam_;
  ReplayBatch sampled_;
  ReplayBatchT<T> batch_;
  nn::Mat<T> y_, dq_, dq2_, eps_next_, eps_, d_action_, d_log_prob_, d_raw_, act_obs_, act_eps_;
  LearnerStats stats_;
};

using SacLearner = SacLearnerT<float>;

extern template class SacLearnerT<float>;
extern template class SacLearnerT<double>;

}  // namespace pf
