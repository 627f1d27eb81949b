#include "agent/ddpg_learner.h"

#include <cmath>
#include <cstring>
#include <type_traits>

#include "agent/learner_steps.h"
#include "common/error.h"
#include "nn/policy.h"

namespace pf {

namespace {

constexpr int kActionDim = 2;

}  // namespace

template <typename T>
DdpgLearnerT<T>::DdpgLearnerT(const LearnerParams& params, const NetworkShape& shape, std::uint64_t seed)
    : p_(CheckedForLearner(params, shape)),
      shape_(shape),
      actor_(shape_.actor_settings(), p_.batch_size),
      actor_targ_(shape_.actor_settings(), p_.batch_size, nn::kForwardOnly),
      critic_(shape_.critic_settings(), p_.batch_size),
      critic_targ_(shape_.critic_settings(), p_.batch_size, nn::kForwardOnly),
      actor_adam_(actor_.params_size(), nn::AdamParams{p_.actor_lr}),
      critic_adam_(critic_.params_size(), nn::AdamParams{p_.critic_lr, 0.9, 0.999, 1e-8, p_.critic_weight_decay}),
      sampled_(shape_.obs_dim, kActionDim, p_.batch_size) {
  if constexpr (!std::is_same_v<T, float>) batch_.Resize(shape_.obs_dim, kActionDim, p_.batch_size);
  y_.setZero(1, p_.batch_size);
  dq_.setZero(1, p_.batch_size);
  act_obs_.setZero(shape_.obs_dim, 1);
  std::uint64_t s = seed;
  Rng actor_rng(Rng::SplitMix64(s));
  Rng critic_rng(Rng::SplitMix64(s));
  actor_.Init(actor_rng);
  critic_.Init(critic_rng);
  actor_targ_.CopyFrom(actor_);
  critic_targ_.CopyFrom(critic_);
}

template <typename T>
void DdpgLearnerT<T>::Act(const float* obs, float* action) {
  ActDeterministic(actor_, act_obs_, obs, action);
}

template <typename T>
void DdpgLearnerT<T>::Update(const ReplayBuffer& buffer, Rng& rng) {
  buffer.Sample(rng, p_.batch_size, &sampled_);
  if constexpr (std::is_same_v<T, float>) {
    UpdateOnBatch(sampled_);
  } else {
    CastBatch(sampled_, &batch_);
    UpdateOnBatch(batch_);
  }
}

template <typename T>
void DdpgLearnerT<T>::UpdateOnBatch(const ReplayBatchT<T>& b) {
  const int n = b.size;
  if (n < 1 || n > p_.batch_size) throw Error("ddpg: batch size " + std::to_string(n) + " out of range");
  const auto s = b.obs.leftCols(n);
  const auto r = b.reward.leftCols(n);
  const auto s_next = b.next_obs.leftCols(n);
  const auto d = b.done.leftCols(n);
  auto y = y_.leftCols(n);
  const T gamma = static_cast<T>(p_.gamma), tau = static_cast<T>(p_.tau);

  // Critic target: y = r + gamma (1 - d) Q_targ(s', mu_targ(s')), target actor in eval mode.
  actor_targ_.Forward(s_next, nn::BnMode::kEval);
  critic_targ_.Forward(s_next, actor_targ_.output(n));
  y = r.array() + gamma * (T(1) - d.array()) * critic_targ_.q(n).array();

  // Critic: minimise mean (Q(s, a) - y)^2.
  stats_.critic_loss = CriticStepTowards(critic_, critic_adam_, b, n, y_, dq_);
  stats_.mean_q = static_cast<double>(critic_.q(n).sum()) / n;

  // Actor: minimise -mean Q(s, mu(s)), actor in train mode; only the actor steps.
  stats_.actor_loss = DeterministicActorStep<T>(actor_, actor_adam_, critic_, s, dq_);

  // Polyak averaging of both targets, BatchNorm running statistics included.
  actor_targ_.PolyakFrom(actor_, tau);
  critic_targ_.PolyakFrom(critic_, tau);
}

template <typename T>
void DdpgLearnerT<T>::SetLearningRates(double actor_lr, double critic_lr) {
  CheckLearningRates("ddpg", actor_lr, critic_lr);
  actor_adam_.set_lr(actor_lr);
  critic_adam_.set_lr(critic_lr);
}

template <typename T>
std::vector<NamedAdam<T>> DdpgLearnerT<T>::Optimizers() {
  return {{"actor_adam", &actor_adam_}, {"critic_adam", &critic_adam_}};
}

template <typename T>
std::vector<nn::Tensor> DdpgLearnerT<T>::ActorTensors() const {
  return nn::ToTensors(actor_);
}

template <typename T>
std::vector<nn::TensorView<T>> DdpgLearnerT<T>::StateTensors() {
  std::vector<nn::TensorView<T>> out;
  AppendNetworkTensors<T>(&out, {{"actor/", &actor_},
                                 {"actor_target/", &actor_targ_},
                                 {"critic/", &critic_},
                                 {"critic_target/", &critic_targ_}});
  AppendAdamMoments<T>(&out, "actor_adam/", actor_, actor_adam_);
  AppendAdamMoments<T>(&out, "critic_adam/", critic_, critic_adam_);
  return out;
}

template class DdpgLearnerT<float>;
template class DdpgLearnerT<double>;

}  // namespace pf
