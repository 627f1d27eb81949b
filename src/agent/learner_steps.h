// Pieces of the learners that more than one algorithm uses: acting on one
// observation, one critic's step towards a target, and the deterministic
// actor's step (DDPG's and TD3's).
#pragma once

#include <cmath>
#include <initializer_list>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "agent/replay_buffer.h"
#include "common/error.h"
#include "nn/adam.h"
#include "nn/networks.h"
#include "nn/tensor.h"

namespace pf {

// Throws pf::Error "ALGORITHM: learning rates must be finite and > 0"
// unless both are.
inline void CheckLearningRates(const char* algorithm, double actor_lr, double critic_lr) {
  if (!std::isfinite(actor_lr) || actor_lr <= 0 || !std::isfinite(critic_lr) || critic_lr <= 0)
    throw Error(std::string(algorithm) + ": learning rates must be finite and > 0");
}

// Appends the named views of each network's parameters and buffers, each
// under its prefix ("actor/fc1.weight", ..., "actor/bn1.running_mean", ...).
template <typename T>
void AppendNetworkTensors(std::vector<nn::TensorView<T>>* out,
                          std::initializer_list<std::pair<const char*, nn::Network<T>*>> nets) {
  for (const auto& [prefix, net] : nets)
    for (auto& v : net->Tensors(prefix)) out->push_back(std::move(v));
}

// Appends the named views of `adam`'s two moment estimates (laid out like
// `net`'s parameters): PREFIX "exp_avg/..." then PREFIX "exp_avg_sq/...".
template <typename T>
void AppendAdamMoments(std::vector<nn::TensorView<T>>* out, const std::string& prefix, const nn::Network<T>& net,
                       nn::Adam<T>& adam) {
  for (auto& v : nn::Views<T>(net.param_layout(), adam.exp_avg().data(), prefix + "exp_avg/")) out->push_back(std::move(v));
  for (auto& v : nn::Views<T>(net.param_layout(), adam.exp_avg_sq().data(), prefix + "exp_avg_sq/"))
    out->push_back(std::move(v));
}

// The actor on one observation (obs_dim floats), running BatchNorm
// statistics; the result in actor.output(1). `obs_workspace` ([obs_dim, 1])
// holds the observation in T when T is not float.
template <typename T>
void ForwardOneObservation(nn::Actor<T>& actor, nn::Mat<T>& obs_workspace, const float* obs) {
  const int obs_dim = actor.settings().obs_dim;
  if constexpr (std::is_same_v<T, float>) {
    actor.Forward(Eigen::Map<const nn::Mat<float>>(obs, obs_dim, 1), nn::BnMode::kEval);
  } else {
    obs_workspace = Eigen::Map<const nn::Mat<float>>(obs, obs_dim, 1).cast<T>();
    actor.Forward(obs_workspace, nn::BnMode::kEval);
  }
}

// A deterministic actor's action on one observation: 2 floats in [-1, 1].
template <typename T>
void ActDeterministic(nn::Actor<T>& actor, nn::Mat<T>& obs_workspace, const float* obs, float* action) {
  ForwardOneObservation(actor, obs_workspace, obs);
  action[0] = static_cast<float>(actor.output(1)(0, 0));
  action[1] = static_cast<float>(actor.output(1)(1, 0));
}

// One critic's step towards the targets y ([1, >= n]): minimise
// mean_batch (Q(s, a) - y)^2 with Adam; `dq` is a [1, >= n] workspace.
// Returns the loss before the step.
template <typename T>
double CriticStepTowards(nn::Critic<T>& critic, nn::Adam<T>& adam, const ReplayBatchT<T>& b, int n,
                         const nn::Mat<T>& y, nn::Mat<T>& dq_buffer) {
  auto dq = dq_buffer.leftCols(n);
  critic.Forward(b.obs.leftCols(n), b.action.leftCols(n));
  dq = critic.q(n) - y.leftCols(n);
  const double loss = static_cast<double>(dq.squaredNorm()) / n;
  dq *= T(2) / T(n);
  critic.Backward(dq, {/*params=*/true, /*action=*/false, /*obs=*/false});
  adam.Step(critic.params(), critic.grads());
  return loss;
}

// The deterministic actor's step through `critic`: minimise -mean_batch
// Q(s, mu(s)) with the actor in train mode (batch statistics; its running
// statistics are updated); only the actor steps (Adam). `dq` is a [1, >= n]
// workspace. Returns the actor's loss before the step.
template <typename T>
double DeterministicActorStep(nn::Actor<T>& actor, nn::Adam<T>& adam, nn::Critic<T>& critic,
                              const nn::CMatRef<T>& s, nn::Mat<T>& dq_buffer) {
  const Eigen::Index n = s.cols();
  auto dq = dq_buffer.leftCols(n);
  actor.Forward(s, nn::BnMode::kTrain);
  critic.Forward(s, actor.output(n));
  const double loss = -static_cast<double>(critic.q(n).sum()) / n;
  dq.setConstant(T(-1) / T(n));
  critic.Backward(dq, {/*params=*/false, /*action=*/true, /*obs=*/false});
  actor.Backward(critic.d_action(n));
  adam.Step(actor.params(), actor.grads());
  return loss;
}

}  // namespace pf
