#include "agent/ddpg_learner.h"

#include <cmath>
#include <cstring>
#include <istream>
#include <ostream>
#include <type_traits>

#include "agent/learner_steps.h"
#include "common/error.h"
#include "common/worker_team.h"
#include "nn/policy.h"

namespace pf {

namespace {

constexpr char kMagic[8] = {'P', 'F', 'D', 'D', 'P', 'G', '0', '1'};
constexpr int kActionDim = 2;

bool Finite(double v) { return std::isfinite(v); }

template <typename V>
void Put(std::ostream& out, V v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(v));
}
template <typename V>
V Get(std::istream& in) {
  V v{};
  in.read(reinterpret_cast<char*>(&v), sizeof(v));
  if (!in) throw Error("ddpg: truncated learner checkpoint");
  return v;
}
template <typename T>
void PutArray(std::ostream& out, const nn::Vec<T>& a) {
  Put<std::uint64_t>(out, static_cast<std::uint64_t>(a.size()));
  out.write(reinterpret_cast<const char*>(a.data()), static_cast<std::streamsize>(sizeof(T) * a.size()));
}
template <typename T>
void GetArray(std::istream& in, T* data, std::size_t size, const char* what) {
  const auto n = Get<std::uint64_t>(in);
  if (n != size) throw Error(std::string("ddpg: learner checkpoint does not match this architecture (") + what + ")");
  in.read(reinterpret_cast<char*>(data), static_cast<std::streamsize>(sizeof(T) * size));
  if (!in) throw Error("ddpg: truncated learner checkpoint");
  for (std::size_t i = 0; i < size; ++i)
    if (!std::isfinite(data[i])) throw Error(std::string("ddpg: learner checkpoint holds a non-finite value (") + what + ")");
}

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
  if (p_.threads == 2) parts_ = std::make_unique<WorkerTeam>();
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
  if (parts_) return UpdateOnBatchSplit(b, *parts_);
  const int n = b.size;
  if (n < 1 || n > p_.batch_size) throw Error("ddpg: batch size " + std::to_string(n) + " out of range");
  const auto s = b.obs.leftCols(n);
  const auto a = b.action.leftCols(n);
  const auto r = b.reward.leftCols(n);
  const auto s_next = b.next_obs.leftCols(n);
  const auto d = b.done.leftCols(n);
  auto y = y_.leftCols(n);
  auto dq = dq_.leftCols(n);
  const T gamma = static_cast<T>(p_.gamma), tau = static_cast<T>(p_.tau);

  // Critic target: y = r + gamma (1 - d) Q_targ(s', mu_targ(s')), target actor in eval mode.
  actor_targ_.Forward(s_next, nn::BnMode::kEval);
  critic_targ_.Forward(s_next, actor_targ_.output(n));
  y = r.array() + gamma * (T(1) - d.array()) * critic_targ_.q(n).array();

  // Critic: minimise mean (Q(s, a) - y)^2.
  critic_.Forward(s, a);
  dq = critic_.q(n) - y;
  stats_.critic_loss = static_cast<double>(dq.squaredNorm()) / n;
  stats_.mean_q = static_cast<double>(critic_.q(n).sum()) / n;
  dq *= T(2) / T(n);
  critic_.Backward(dq, {/*params=*/true, /*action=*/false, /*obs=*/false});
  critic_adam_.Step(critic_.params(), critic_.grads());

  // Actor: minimise -mean Q(s, mu(s)), actor in train mode; only the actor steps.
  actor_.Forward(s, nn::BnMode::kTrain);
  critic_.Forward(s, actor_.output(n));
  stats_.actor_loss = -static_cast<double>(critic_.q(n).sum()) / n;
  dq.setConstant(T(-1) / T(n));
  critic_.Backward(dq, {/*params=*/false, /*action=*/true, /*obs=*/false});
  actor_.Backward(critic_.d_action(n));
  actor_adam_.Step(actor_.params(), actor_.grads());

  // Polyak averaging of both targets, BatchNorm running statistics included.
  actor_targ_.PolyakFrom(actor_, tau);
  critic_targ_.PolyakFrom(critic_, tau);
}

template <typename T>
void DdpgLearnerT<T>::UpdateOnBatchSplit(const ReplayBatchT<T>& b, nn::TwoParts& parts) {
  const int n = b.size;
  if (n < 1 || n > p_.batch_size) throw Error("ddpg: batch size " + std::to_string(n) + " out of range");
  const auto s = b.obs.leftCols(n);
  const auto a = b.action.leftCols(n);
  const auto s_next = b.next_obs.leftCols(n);
  auto dq = dq_.leftCols(n);
  const T gamma = static_cast<T>(p_.gamma), tau = static_cast<T>(p_.tau);

  // Critic target (target actor in eval mode), then the critic on (s, a),
  // per sample: y = r + gamma (1 - d) Q_targ(s', mu_targ(s')), dq = Q - y.
  actor_targ_.Forward(s_next, nn::BnMode::kEval, parts);
  parts.Run([&](int part) {
    const nn::PartRange c = nn::SplitRange(n, part);
    const Eigen::Index j = c.begin, m = c.size();
    critic_targ_.ForwardCols(s_next, actor_targ_.output(n), c);
    y_.row(0).segment(j, m) = b.reward.row(0).segment(j, m).array() +
                              gamma * (T(1) - b.done.row(0).segment(j, m).array()) *
                                  critic_targ_.q(n).row(0).segment(j, m).array();
    critic_.ForwardCols(s, a, c);
    dq_.row(0).segment(j, m) = critic_.q(n).row(0).segment(j, m) - y_.row(0).segment(j, m);
  });
  stats_.critic_loss = static_cast<double>(dq.squaredNorm()) / n;
  stats_.mean_q = static_cast<double>(critic_.q(n).sum()) / n;
  dq *= T(2) / T(n);
  critic_.BackwardParams(dq, parts);
  critic_adam_.Step(critic_.params(), critic_.grads(), parts);

  // Actor: minimise -mean Q(s, mu(s)), actor in train mode; only the actor steps.
  stats_.actor_loss = DeterministicActorStepSplit<T>(actor_, actor_adam_, critic_, s, dq_, parts);

  // Polyak averaging of both targets, BatchNorm running statistics included.
  parts.Run([&](int part) {
    actor_targ_.PolyakFromPart(actor_, tau, part);
    critic_targ_.PolyakFromPart(critic_, tau, part);
  });
}

template <typename T>
void DdpgLearnerT<T>::SetLearningRates(double actor_lr, double critic_lr) {
  CheckLearningRates("ddpg", actor_lr, critic_lr);
  actor_adam_.set_lr(actor_lr);
  critic_adam_.set_lr(critic_lr);
}

template <typename T>
void DdpgLearnerT<T>::Save(std::ostream& out) const {
  out.write(kMagic, sizeof(kMagic));
  Put<std::uint32_t>(out, sizeof(T));
  for (int v : {shape_.obs_dim, shape_.actor_hidden, shape_.actor_head_hidden, shape_.critic_hidden, shape_.batch_norm ? 1 : 0})
    Put<std::int32_t>(out, v);
  for (const nn::Network<T>* net :
       {static_cast<const nn::Network<T>*>(&actor_), static_cast<const nn::Network<T>*>(&actor_targ_),
        static_cast<const nn::Network<T>*>(&critic_), static_cast<const nn::Network<T>*>(&critic_targ_)}) {
    PutArray<T>(out, Eigen::Map<const nn::Vec<T>>(net->params(), net->params_size()));
    PutArray<T>(out, Eigen::Map<const nn::Vec<T>>(net->buffers(), net->buffers_size()));
  }
  for (const nn::Adam<T>* adam : {&actor_adam_, &critic_adam_}) {
    PutArray<T>(out, adam->exp_avg());
    PutArray<T>(out, adam->exp_avg_sq());
    Put<std::int64_t>(out, adam->step_count());
    Put<double>(out, adam->params().lr);
  }
  if (!out) throw Error("ddpg: writing the learner checkpoint failed");
}

template <typename T>
void DdpgLearnerT<T>::Load(std::istream& in) {
  char magic[sizeof(kMagic)];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    throw Error("ddpg: not a learner checkpoint (bad magic)");
  if (Get<std::uint32_t>(in) != sizeof(T)) throw Error("ddpg: learner checkpoint has another number type");
  for (int v : {shape_.obs_dim, shape_.actor_hidden, shape_.actor_head_hidden, shape_.critic_hidden, shape_.batch_norm ? 1 : 0})
    if (Get<std::int32_t>(in) != v)
      throw Error("ddpg: learner checkpoint was made with another architecture (obs_dim / widths / batch_norm)");
  for (nn::Network<T>* net : {static_cast<nn::Network<T>*>(&actor_), static_cast<nn::Network<T>*>(&actor_targ_),
                              static_cast<nn::Network<T>*>(&critic_), static_cast<nn::Network<T>*>(&critic_targ_)}) {
    GetArray<T>(in, net->params(), net->params_size(), "parameters");
    GetArray<T>(in, net->buffers(), net->buffers_size(), "buffers");
  }
  for (nn::Adam<T>* adam : {&actor_adam_, &critic_adam_}) {
    GetArray<T>(in, adam->exp_avg().data(), adam->exp_avg().size(), "adam");
    GetArray<T>(in, adam->exp_avg_sq().data(), adam->exp_avg_sq().size(), "adam");
    if (adam->exp_avg_sq().size() > 0 && adam->exp_avg_sq().minCoeff() < T(0))
      throw Error("ddpg: learner checkpoint has a negative Adam second moment");
    const auto steps = Get<std::int64_t>(in);
    const auto lr = Get<double>(in);
    // 2^50 updates lie centuries away; beyond, the count could overflow when incremented.
    if (steps < 0 || steps > (std::int64_t{1} << 50))
      throw Error("ddpg: learner checkpoint has an Adam step count outside [0, 2^50]");
    if (!Finite(lr) || lr <= 0) throw Error("ddpg: learner checkpoint has an Adam learning rate that is not > 0");
    adam->set_step_count(steps);
    adam->set_lr(lr);
  }
}

template <typename T>
std::vector<nn::Tensor> DdpgLearnerT<T>::ActorTensors() const {
  return nn::ToTensors(actor_);
}

template <typename T>
std::vector<nn::TensorView<T>> DdpgLearnerT<T>::StateTensors() {
  std::vector<nn::TensorView<T>> out;
  auto add = [&](std::vector<nn::TensorView<T>> v) {
    for (auto& t : v) out.push_back(std::move(t));
  };
  add(actor_.Tensors("actor/"));
  add(actor_targ_.Tensors("actor_target/"));
  add(critic_.Tensors("critic/"));
  add(critic_targ_.Tensors("critic_target/"));
  AppendAdamMoments<T>(&out, "actor_adam/", actor_, actor_adam_);
  AppendAdamMoments<T>(&out, "critic_adam/", critic_, critic_adam_);
  return out;
}

template class DdpgLearnerT<float>;
template class DdpgLearnerT<double>;

}  // namespace pf
