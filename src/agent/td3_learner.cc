#include "agent/td3_learner.h"

#include <type_traits>

#include "agent/learner_steps.h"
#include "common/error.h"
#include "nn/policy.h"

namespace pf {

namespace {

constexpr int kActionDim = 2;

}  // namespace

template <typename T>
Td3LearnerT<T>::Td3LearnerT(const LearnerParams& params, const NetworkShape& shape, std::uint64_t seed)
    : p_(CheckedForLearner(params, shape)),
      shape_(shape),
      actor_(shape_.actor_settings(), p_.batch_size),
      actor_targ_(shape_.actor_settings(), p_.batch_size, nn::kForwardOnly),
      critic1_(shape_.critic_settings(), p_.batch_size),
      critic1_targ_(shape_.critic_settings(), p_.batch_size, nn::kForwardOnly),
      critic2_(shape_.critic_settings(), p_.batch_size),
      critic2_targ_(shape_.critic_settings(), p_.batch_size, nn::kForwardOnly),
      actor_adam_(actor_.params_size(), nn::AdamParams{p_.actor_lr}),
      critic1_adam_(critic1_.params_size(), nn::AdamParams{p_.critic_lr, 0.9, 0.999, 1e-8, p_.critic_weight_decay}),
      critic2_adam_(critic2_.params_size(), nn::AdamParams{p_.critic_lr, 0.9, 0.999, 1e-8, p_.critic_weight_decay}),
      sampled_(shape_.obs_dim, kActionDim, p_.batch_size) {
  if constexpr (!std::is_same_v<T, float>) batch_.Resize(shape_.obs_dim, kActionDim, p_.batch_size);
  y_.setZero(1, p_.batch_size);
  dq_.setZero(1, p_.batch_size);
  z_.setZero(kActionDim, p_.batch_size);
  a_next_.setZero(kActionDim, p_.batch_size);
  act_obs_.setZero(shape_.obs_dim, 1);
  std::uint64_t s = seed;
  Rng actor_rng(Rng::SplitMix64(s));
  Rng critic1_rng(Rng::SplitMix64(s));
  Rng critic2_rng(Rng::SplitMix64(s));
  actor_.Init(actor_rng);
  critic1_.Init(critic1_rng);
  critic2_.Init(critic2_rng);
  actor_targ_.CopyFrom(actor_);
  critic1_targ_.CopyFrom(critic1_);
  critic2_targ_.CopyFrom(critic2_);
}

template <typename T>
void Td3LearnerT<T>::Act(const float* obs, float* action) {
  ActDeterministic(actor_, act_obs_, obs, action);
}

template <typename T>
void Td3LearnerT<T>::Update(const ReplayBuffer& buffer, Rng& rng) {
  buffer.Sample(rng, p_.batch_size, &sampled_);
  for (int j = 0; j < sampled_.size; ++j)
    for (int i = 0; i < kActionDim; ++i) z_(i, j) = static_cast<T>(rng.Normal());
  if constexpr (std::is_same_v<T, float>) {
    UpdateOnBatch(sampled_, z_);
  } else {
    CastBatch(sampled_, &batch_);
    UpdateOnBatch(batch_, z_);
  }
}

template <typename T>
void Td3LearnerT<T>::UpdateOnBatch(const ReplayBatchT<T>& b, const nn::Mat<T>& z) {
  const int n = b.size;
  if (n < 1 || n > p_.batch_size) throw Error("td3: batch size " + std::to_string(n) + " out of range");
  if (z.rows() != kActionDim || z.cols() < n) throw Error("td3: smoothing noise has the wrong size");
  const auto s = b.obs.leftCols(n);
  const auto s_next = b.next_obs.leftCols(n);
  auto y = y_.leftCols(n);
  auto a_next = a_next_.leftCols(n);
  const T gamma = static_cast<T>(p_.gamma), tau = static_cast<T>(p_.tau);
  const T sigma = static_cast<T>(p_.td3.policy_noise), clip = static_cast<T>(p_.td3.noise_clip);

  // Target: a' = clip(mu_targ(s') + clip(sigma z, -c, c), -1, 1), the smaller target Q.
  actor_targ_.Forward(s_next, nn::BnMode::kEval);
  a_next = (actor_targ_.output(n).array() + (sigma * z.leftCols(n).array()).cwiseMax(-clip).cwiseMin(clip))
               .cwiseMax(T(-1))
               .cwiseMin(T(1));
  critic1_targ_.Forward(s_next, a_next);
  critic2_targ_.Forward(s_next, a_next);
  y = b.reward.leftCols(n).array() + gamma * (T(1) - b.done.leftCols(n).array()) *
                                         critic1_targ_.q(n).array().min(critic2_targ_.q(n).array());

  // Both critics towards y.
  stats_.critic_loss = CriticStepTowards(critic1_, critic1_adam_, b, n, y_, dq_);
  stats_.mean_q = static_cast<double>(critic1_.q(n).sum()) / n;
  stats_.critic_loss += CriticStepTowards(critic2_, critic2_adam_, b, n, y_, dq_);
  if (critic1_adam_.step_count() % p_.td3.policy_delay != 0) return;

  // Delayed: the actor on Q1 (train mode), then all three targets.
  stats_.actor_loss = DeterministicActorStep<T>(actor_, actor_adam_, critic1_, s, dq_);
  actor_targ_.PolyakFrom(actor_, tau);
  critic1_targ_.PolyakFrom(critic1_, tau);
  critic2_targ_.PolyakFrom(critic2_, tau);
}

template <typename T>
void Td3LearnerT<T>::SetLearningRates(double actor_lr, double critic_lr) {
  CheckLearningRates("td3", actor_lr, critic_lr);
  actor_adam_.set_lr(actor_lr);
  critic1_adam_.set_lr(critic_lr);
  critic2_adam_.set_lr(critic_lr);
}

template <typename T>
std::vector<NamedAdam<T>> Td3LearnerT<T>::Optimizers() {
  return {{"actor_adam", &actor_adam_}, {"critic1_adam", &critic1_adam_}, {"critic2_adam", &critic2_adam_}};
}

template <typename T>
std::vector<nn::Tensor> Td3LearnerT<T>::ActorTensors() const {
  return nn::ToTensors(actor_);
}

template <typename T>
std::vector<nn::TensorView<T>> Td3LearnerT<T>::StateTensors() {
  std::vector<nn::TensorView<T>> out;
  AppendNetworkTensors<T>(&out, {{"actor/", &actor_},
                                 {"actor_target/", &actor_targ_},
                                 {"critic1/", &critic1_},
                                 {"critic1_target/", &critic1_targ_},
                                 {"critic2/", &critic2_},
                                 {"critic2_target/", &critic2_targ_}});
  AppendAdamMoments<T>(&out, "actor_adam/", actor_, actor_adam_);
  AppendAdamMoments<T>(&out, "critic1_adam/", critic1_, critic1_adam_);
  AppendAdamMoments<T>(&out, "critic2_adam/", critic2_, critic2_adam_);
  return out;
}

template class Td3LearnerT<float>;
template class Td3LearnerT<double>;

}  // namespace pf
