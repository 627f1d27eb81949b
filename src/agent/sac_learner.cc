#include "agent/sac_learner.h"

#include <cmath>
#include <type_traits>

#include "agent/learner_steps.h"
#include "common/error.h"
#include "nn/policy.h"

namespace pf {

namespace {

constexpr int kActionDim = 2;

nn::ActorSettings GaussianActor(const NetworkShape& shape) {
  nn::ActorSettings s = shape.actor_settings();
  s.gaussian = true;
  return s;
}

}  // namespace

template <typename T>
SacLearnerT<T>::SacLearnerT(const LearnerParams& params, const NetworkShape& shape, std::uint64_t seed)
    : p_(CheckedForLearner(params, shape)),
      shape_(shape),
      actor_(GaussianActor(shape_), p_.batch_size),
      critic1_(shape_.critic_settings(), p_.batch_size),
      critic1_targ_(shape_.critic_settings(), p_.batch_size, nn::kForwardOnly),
      critic2_(shape_.critic_settings(), p_.batch_size),
      critic2_targ_(shape_.critic_settings(), p_.batch_size, nn::kForwardOnly),
      head_(p_.batch_size, p_.sac.log_std_min, p_.sac.log_std_max),
      act_head_(1, p_.sac.log_std_min, p_.sac.log_std_max),
      actor_adam_(actor_.params_size(), nn::AdamParams{p_.actor_lr}),
      critic1_adam_(critic1_.params_size(), nn::AdamParams{p_.critic_lr, 0.9, 0.999, 1e-8, p_.critic_weight_decay}),
      critic2_adam_(critic2_.params_size(), nn::AdamParams{p_.critic_lr, 0.9, 0.999, 1e-8, p_.critic_weight_decay}),
      alpha_adam_(1, nn::AdamParams{p_.critic_lr}),
      sampled_(shape_.obs_dim, kActionDim, p_.batch_size) {
  if constexpr (!std::is_same_v<T, float>) batch_.Resize(shape_.obs_dim, kActionDim, p_.batch_size);
  log_alpha_.setConstant(1, static_cast<T>(std::log(p_.sac.alpha_init)));
  log_alpha_grad_.setZero(1);
  for (nn::Mat<T>* m : {&y_, &dq_, &dq2_, &d_log_prob_}) m->setZero(1, p_.batch_size);
  for (nn::Mat<T>* m : {&eps_next_, &eps_, &d_action_}) m->setZero(kActionDim, p_.batch_size);
  d_raw_.setZero(2 * kActionDim, p_.batch_size);
  act_obs_.setZero(shape_.obs_dim, 1);
  act_eps_.setZero(kActionDim, 1);
  std::uint64_t s = seed;
  Rng actor_rng(Rng::SplitMix64(s));
  Rng critic1_rng(Rng::SplitMix64(s));
  Rng critic2_rng(Rng::SplitMix64(s));
  actor_.Init(actor_rng);
  critic1_.Init(critic1_rng);
  critic2_.Init(critic2_rng);
  critic1_targ_.CopyFrom(critic1_);
  critic2_targ_.CopyFrom(critic2_);
}

template <typename T>
void SacLearnerT<T>::ActorForwardEval(const float* obs) {
  ForwardOneObservation(actor_, act_obs_, obs);
}

template <typename T>
void SacLearnerT<T>::Act(const float* obs, float* action) {
  ActorForwardEval(obs);
  act_eps_ = actor_.output(1).topRows(kActionDim).array().tanh();  // tanh(mean), as the policy file acts
  action[0] = static_cast<float>(act_eps_(0, 0));
  action[1] = static_cast<float>(act_eps_(1, 0));
}

template <typename T>
void SacLearnerT<T>::ActExploring(const float* obs, Rng& rng, float* action) {
  ActorForwardEval(obs);
  act_eps_(0, 0) = static_cast<T>(rng.Normal());
  act_eps_(1, 0) = static_cast<T>(rng.Normal());
  act_head_.Forward(actor_.output(1), act_eps_);
  action[0] = static_cast<float>(act_head_.action(1)(0, 0));
  action[1] = static_cast<float>(act_head_.action(1)(1, 0));
}

template <typename T>
void SacLearnerT<T>::Update(const ReplayBuffer& buffer, Rng& rng) {
  buffer.Sample(rng, p_.batch_size, &sampled_);
  for (nn::Mat<T>* eps : {&eps_next_, &eps_})
    for (int j = 0; j < sampled_.size; ++j)
      for (int i = 0; i < kActionDim; ++i) (*eps)(i, j) = static_cast<T>(rng.Normal());
  if constexpr (std::is_same_v<T, float>) {
    UpdateOnBatch(sampled_, eps_next_, eps_);
  } else {
    CastBatch(sampled_, &batch_);
    UpdateOnBatch(batch_, eps_next_, eps_);
  }
}

template <typename T>
void SacLearnerT<T>::UpdateOnBatch(const ReplayBatchT<T>& b, const nn::Mat<T>& eps_next, const nn::Mat<T>& eps) {
  const int n = b.size;
  if (n < 1 || n > p_.batch_size) throw Error("sac: batch size " + std::to_string(n) + " out of range");
  if (eps_next.rows() != kActionDim || eps_next.cols() < n || eps.rows() != kActionDim || eps.cols() < n)
    throw Error("sac: policy noise has the wrong size");
  const auto s = b.obs.leftCols(n);
  const auto s_next = b.next_obs.leftCols(n);
  auto y = y_.leftCols(n);
  const T gamma = static_cast<T>(p_.gamma), tau = static_cast<T>(p_.tau);
  const T alpha = std::exp(log_alpha_(0));

  // 1. Target: a' ~ pi(s'), the smaller target Q minus alpha log pi.
  actor_.Forward(s_next, nn::BnMode::kEval);
  head_.Forward(actor_.output(n), eps_next.leftCols(n));
  critic1_targ_.Forward(s_next, head_.action(n));
  critic2_targ_.Forward(s_next, head_.action(n));
  y = b.reward.leftCols(n).array() +
      gamma * (T(1) - b.done.leftCols(n).array()) *
          (critic1_targ_.q(n).array().min(critic2_targ_.q(n).array()) - alpha * head_.log_prob(n).array());

  // 2. Both critics towards y.
  stats_.critic_loss = CriticStepTowards(critic1_, critic1_adam_, b, n, y_, dq_);
  stats_.mean_q = static_cast<double>(critic1_.q(n).sum()) / n;
  stats_.critic_loss += CriticStepTowards(critic2_, critic2_adam_, b, n, y_, dq_);

  // 3. Actor: mean(alpha log pi(a~|s) - min_i Q_i(s, a~)), batch statistics.
  actor_.Forward(s, nn::BnMode::kTrain);
  head_.Forward(actor_.output(n), eps.leftCols(n));
  critic1_.Forward(s, head_.action(n));
  critic2_.Forward(s, head_.action(n));
  const auto q1 = critic1_.q(n).array(), q2 = critic2_.q(n).array();
  stats_.actor_loss = static_cast<double>((alpha * head_.log_prob(n).array() - q1.min(q2)).sum()) / n;
  auto dq1 = dq_.leftCols(n), dq2 = dq2_.leftCols(n);
  dq1 = (q1 <= q2).select(T(-1) / T(n), T(0) * q1).matrix();
  dq2 = (q1 <= q2).select(T(0) * q2, T(-1) / T(n)).matrix();
  critic1_.Backward(dq1, {/*params=*/false, /*action=*/true, /*obs=*/false});
  critic2_.Backward(dq2, {/*params=*/false, /*action=*/true, /*obs=*/false});
  d_action_.leftCols(n) = critic1_.d_action(n) + critic2_.d_action(n);
  d_log_prob_.leftCols(n).setConstant(alpha / T(n));
  head_.Backward(d_action_.leftCols(n), d_log_prob_.leftCols(n), d_raw_.leftCols(n));
  actor_.Backward(d_raw_.leftCols(n));
  actor_adam_.Step(actor_.params(), actor_.grads());

  // 4. Temperature towards the target entropy (log pi of the actor's sample, before its step).
  if (p_.sac.autotune) {
    log_alpha_grad_(0) = -(head_.log_prob(n).sum() / T(n) + static_cast<T>(p_.sac.target_entropy));
    alpha_adam_.Step(log_alpha_.data(), log_alpha_grad_.data());
  }

  // 5. Targets.
  critic1_targ_.PolyakFrom(critic1_, tau);
  critic2_targ_.PolyakFrom(critic2_, tau);
}

template <typename T>
void SacLearnerT<T>::SetLearningRates(double actor_lr, double critic_lr) {
  CheckLearningRates("sac", actor_lr, critic_lr);
  actor_adam_.set_lr(actor_lr);
  critic1_adam_.set_lr(critic_lr);
  critic2_adam_.set_lr(critic_lr);
  alpha_adam_.set_lr(critic_lr);
}

template <typename T>
std::vector<NamedAdam<T>> SacLearnerT<T>::Optimizers() {
  return {{"actor_adam", &actor_adam_},
          {"critic1_adam", &critic1_adam_},
          {"critic2_adam", &critic2_adam_},
          {"alpha_adam", &alpha_adam_}};
}

template <typename T>
std::vector<nn::Tensor> SacLearnerT<T>::ActorTensors() const {
  std::vector<nn::Tensor> out;
  for (nn::Tensor& t : nn::ToTensors(actor_))
    if (t.name.find(".log_std.") == std::string::npos) out.push_back(std::move(t));
  return out;
}

template <typename T>
std::vector<nn::TensorView<T>> SacLearnerT<T>::StateTensors() {
  std::vector<nn::TensorView<T>> out;
  AppendNetworkTensors<T>(&out, {{"actor/", &actor_},
                                 {"critic1/", &critic1_},
                                 {"critic1_target/", &critic1_targ_},
                                 {"critic2/", &critic2_},
                                 {"critic2_target/", &critic2_targ_}});
  out.push_back({"log_alpha", {1}, log_alpha_.data(), 1});
  AppendAdamMoments<T>(&out, "actor_adam/", actor_, actor_adam_);
  AppendAdamMoments<T>(&out, "critic1_adam/", critic1_, critic1_adam_);
  AppendAdamMoments<T>(&out, "critic2_adam/", critic2_, critic2_adam_);
  out.push_back({"alpha_adam/exp_avg/log_alpha", {1}, alpha_adam_.exp_avg().data(), 1});
  out.push_back({"alpha_adam/exp_avg_sq/log_alpha", {1}, alpha_adam_.exp_avg_sq().data(), 1});
  return out;
}

template class SacLearnerT<float>;
template class SacLearnerT<double>;

}  // namespace pf
