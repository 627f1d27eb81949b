// The actor and critic (docs/training.md), with explicit forward and backward
// passes over preallocated workspaces.
//
//   Actor:  obs -> FC(hidden) -> ReLU -> BN -> FC(hidden) -> ReLU -> BN, then
//           two heads (steer, accel), each FC(head_hidden) -> ReLU -> BN ->
//           FC1 -> tanh; the outputs are concatenated into [steer; accel].
//   Critic: [obs; action] -> FC(hidden) -> ReLU -> FC(hidden) -> ReLU ->
//           FC(hidden) -> ReLU -> FC1.
//
// The two heads are evaluated as one stacked layer (their FC and BN tensors
// are adjacent in memory, so [W_steer; W_accel] is one [2*head_hidden,
// hidden] GEMM and the BN over both is per-feature anyway), which is exactly
// the two separate heads; each keeps its own tensor names.
//
// Tensor names follow a PyTorch state_dict (see tests/pytorch/ddpg_step_ref.py
// for the module these names belong to): "fc1.weight", "bn1.running_var",
// "steer.fc.weight", "steer.bn.bias", "steer.out.weight", ... Parameters
// (trainable) and buffers (BN running statistics) are separate flat arrays.
//
// Initialisation (Init): every FC layer as torch.nn.Linear's default
// (kaiming_uniform with a = sqrt(5), i.e. W, b ~ U(-1/sqrt(fan_in),
// 1/sqrt(fan_in))), except the last layer of each network (the actor's two
// FC1 outputs, the critic's FC1) whose weights and biases are U(-1e-6, 1e-6);
// BN gamma = 1, beta = 0, running mean 0, running var 1. Draws come from
// pf::Rng in registration order, for each FC its weight (row-major) then its
// bias: actor fc1, fc2, steer.fc, accel.fc, steer.out, accel.out; critic fc1,
// fc2, fc3, out.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/rng.h"
#include "nn/layers.h"
#include "nn/tensor.h"

namespace pf::nn {

enum class BnMode {
  kTrain,  // batch statistics, running statistics updated
  kEval,   // running statistics (acting, target networks)
};

// A target network is only ever evaluated: kForwardOnly allocates no
// gradients and no backward workspace (Backward then throws).
enum Trainability { kTrainable, kForwardOnly };

struct ActorSettings {
  int obs_dim = 77;       // input size (docs/environment.md)
  int hidden = 128;       // width of the two trunk layers
  int head_hidden = 128;  // width of each head's hidden layer
  bool batch_norm = true; // BatchNorm after every hidden ReLU
  // SAC's Gaussian policy: each head gets a second FC1 ("<head>.log_std"),
  // and the output is [mean_steer; mean_accel; log_std_steer;
  // log_std_accel] (4 rows, unsquashed: nn/squashed_gaussian.h squashes).
  // The mean heads are exactly the deterministic actor's, so the tensors
  // without the log_std ones are a deterministic actor acting tanh(mean).
  bool gaussian = false;
  // "" if valid, else a message naming the bad field (prefix + field name).
  std::string Validate(const std::string& prefix = "actor.") const;
};

struct CriticSettings {
  int obs_dim = 77;
  int action_dim = 2;
  int hidden = 128;  // width of each of the three hidden layers
  std::string Validate(const std::string& prefix = "critic.") const;
};

// Flat parameter / gradient / buffer arrays shared by both networks.
template <typename T>
class Network {
 public:
  Network(const Network&) = delete;
  Network& operator=(const Network&) = delete;

  T* params() { return params_.data(); }
  const T* params() const { return params_.data(); }
  T* grads() { return grads_.data(); }
  const T* grads() const { return grads_.data(); }
  std::size_t params_size() const { return params_.size(); }  // incl. padding
  T* buffers() { return buffers_.data(); }
  const T* buffers() const { return buffers_.data(); }
  std::size_t buffers_size() const { return buffers_.size(); }
  const TensorLayout& param_layout() const { return param_layout_; }
  const TensorLayout& buffer_layout() const { return buffer_layout_; }
  int max_batch() const { return max_batch_; }
  bool trainable() const { return trainable_; }

  // Parameters then buffers, as named views (a state_dict).
  std::vector<TensorView<T>> Tensors(const std::string& prefix = "");
  std::vector<TensorView<const T>> Tensors(const std::string& prefix = "") const;

  // Copies parameters and buffers from a network of the same settings.
  void CopyFrom(const Network& other);
  // theta <- (1 - rho) theta + rho theta_src, for parameters AND buffers (BN
  // running statistics), so a target network's normalisation follows the
  // online network's instead of staying at its initial values.
  void PolyakFrom(const Network& src, T rho);

 protected:
  Network(int max_batch, Trainability t) : max_batch_(max_batch), trainable_(t == kTrainable) {}
  void Allocate();  // sizes params_, grads_ (if trainable), buffers_ from the layouts
  // Where gradient offset `offset` lives, nullptr for a forward-only network.
  T* grad_at(std::size_t offset) { return trainable_ ? grads_.data() + offset : nullptr; }
  TensorLayout param_layout_, buffer_layout_;
  Vec<T> params_, grads_, buffers_;
  int max_batch_;
  bool trainable_;
};

template <typename T>
class Actor : public Network<T> {
 public:
  // Throws pf::Error on invalid settings or max_batch < 1. Parameters start
  // at zero (BN at its identity); call Init or load tensors.
  Actor(const ActorSettings& settings, int max_batch, Trainability t = kTrainable);

  void Init(Rng& rng);

  // obs: [obs_dim, n], n <= max_batch; kTrain needs n >= 2 with BatchNorm.
  // Result in output(n): [2, n] in [-1, 1] (gaussian: [4, n], see above).
  void Forward(const CMatRef<T>& obs, BnMode mode);
  ConstCols<T> output(Eigen::Index n) const { return out_.leftCols(n); }

  // After Forward(obs, kTrain) with the same n: writes every parameter
  // gradient of sum(d_out .* output). With want_obs_grad also the input
  // gradient, in d_obs(n) (only the gradient checks need it).
  void Backward(const CMatRef<T>& d_out, bool want_obs_grad = false);
  ConstCols<T> d_obs(Eigen::Index n) const { return d_obs_.leftCols(n); }

  const ActorSettings& settings() const { return s_; }

 private:
  ActorSettings s_;
  Dense<T> fc1_, fc2_, heads_fc_;  // heads_fc_: [steer; accel] stacked
  Dense<T> out_steer_, out_accel_;
  Dense<T> log_std_steer_, log_std_accel_;  // gaussian only
  BatchNorm<T> bn1_, bn2_, heads_bn_;
  BatchNormCache<T> bn1_c_, bn2_c_, heads_bn_c_;
  // Forward workspace: a* = ReLU outputs, y* = BN outputs (= a* without BN).
  Mat<T> x_, a1_, y1_, a2_, y2_, ah_, yh_, out_;
  // Backward workspace.
  Mat<T> g1_, g2_, gh_, d_pre_, d_obs_;
  BnMode last_mode_ = BnMode::kEval;
};

template <typename T>
class Critic : public Network<T> {
 public:
  Critic(const CriticSettings& settings, int max_batch, Trainability t = kTrainable);

  void Init(Rng& rng);

  // Q(obs, action): obs [obs_dim, n], action [action_dim, n]; result in q(n).
  void Forward(const CMatRef<T>& obs, const CMatRef<T>& action);
  ConstCols<T> q(Eigen::Index n) const { return q_.leftCols(n); }

  struct Grads {
    bool params = true;   // write the parameter gradients
    bool action = false;  // write d_action(n) (the actor update needs it)
    bool obs = false;     // write d_obs(n) (only the gradient checks need it)
  };
  // After Forward with the same n: gradients of sum(d_q .* q).
  void Backward(const CMatRef<T>& d_q, Grads which);
  ConstCols<T> d_action(Eigen::Index n) const { return d_action_.leftCols(n); }
  ConstCols<T> d_obs(Eigen::Index n) const { return d_obs_.leftCols(n); }

  const CriticSettings& settings() const { return s_; }

 private:
  CriticSettings s_;
  Dense<T> fc1_, fc2_, fc3_, out_;
  Mat<T> in_, h1_, h2_, h3_, q_;  // in_ = [obs; action]
  Mat<T> g1_, g2_, d_in_, d_obs_, d_action_;
};

extern template class Network<float>;
extern template class Network<double>;
extern template class Actor<float>;
extern template class Actor<double>;
extern template class Critic<float>;
extern template class Critic<double>;

}  // namespace pf::nn
