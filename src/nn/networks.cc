#include "nn/networks.h"

#include <cmath>

#include "common/error.h"

namespace pf::nn {

namespace {

std::string CheckWidth(const std::string& field, int v) {
  if (v < 1 || v > 65536) return field + " must be in [1, 65536], got " + std::to_string(v);
  return "";
}

template <typename T>
void FillUniform(Rng& rng, T* data, std::size_t size, double bound) {
  for (std::size_t i = 0; i < size; ++i) data[i] = static_cast<T>(rng.Uniform(-bound, bound));
}

// torch.nn.Linear's default initialisation, or U(-1e-6, 1e-6) for a last layer.
template <typename T>
void InitDense(Rng& rng, const Dense<T>& d, bool last_layer) {
  const double bound = last_layer ? 1e-6 : 1.0 / std::sqrt(static_cast<double>(d.in));
  FillUniform(rng, d.w, static_cast<std::size_t>(d.out) * d.in, bound);
  FillUniform(rng, d.b, static_cast<std::size_t>(d.out), bound);
}

template <typename T>
void InitBatchNorm(const BatchNorm<T>& bn) {
  bn.Gamma().setOnes();
  bn.Beta().setZero();
  bn.RunningMean().setZero();
  bn.RunningVar().setOnes();
}

void CheckBatch(const char* what, Eigen::Index n, int max_batch) {
  if (n < 1 || n > max_batch)
    throw Error(std::string(what) + ": batch of " + std::to_string(n) + " columns, must be in [1, " +
                std::to_string(max_batch) + "]");
}

}  // namespace

std::string ActorSettings::Validate(const std::string& prefix) const {
  for (auto [field, v] : {std::pair{"obs_dim", obs_dim}, {"hidden", hidden}, {"head_hidden", head_hidden}}) {
    std::string e = CheckWidth(prefix + field, v);
    if (!e.empty()) return e;
  }
  return "";
}

std::string CriticSettings::Validate(const std::string& prefix) const {
  for (auto [field, v] : {std::pair{"obs_dim", obs_dim}, {"action_dim", action_dim}, {"hidden", hidden}}) {
    std::string e = CheckWidth(prefix + field, v);
    if (!e.empty()) return e;
  }
  return "";
}

// ---------------------------------------------------------------- Network

template <typename T>
void Network<T>::Allocate() {
  params_.setZero(static_cast<Eigen::Index>(param_layout_.total()));
  if (trainable_) grads_.setZero(static_cast<Eigen::Index>(param_layout_.total()));
  buffers_.setZero(static_cast<Eigen::Index>(buffer_layout_.total()));
}

template <typename T>
std::vector<TensorView<T>> Network<T>::Tensors(const std::string& prefix) {
  auto out = Views<T>(param_layout_, params_.data(), prefix);
  for (auto& v : Views<T>(buffer_layout_, buffers_.data(), prefix)) out.push_back(std::move(v));
  return out;
}

template <typename T>
std::vector<TensorView<const T>> Network<T>::Tensors(const std::string& prefix) const {
  auto out = Views<const T>(param_layout_, params_.data(), prefix);
  for (auto& v : Views<const T>(buffer_layout_, buffers_.data(), prefix)) out.push_back(std::move(v));
  return out;
}

template <typename T>
void Network<T>::CopyFrom(const Network& other) {
  if (other.params_.size() != params_.size() || other.buffers_.size() != buffers_.size())
    throw Error("nn: CopyFrom between networks of different shapes");
  params_ = other.params_;
  buffers_ = other.buffers_;
}

template <typename T>
void Network<T>::PolyakFrom(const Network& src, T rho) {
  params_ = (T(1) - rho) * params_ + rho * src.params_;
  buffers_ = (T(1) - rho) * buffers_ + rho * src.buffers_;
}

// ---------------------------------------------------------------- Actor

template <typename T>
Actor<T>::Actor(const ActorSettings& settings, int max_batch, Trainability t)
    : Network<T>(max_batch, t), s_(settings) {
  const std::string err = s_.Validate();
  if (!err.empty()) throw Error(err);
  if (max_batch < 1) throw Error("actor: max_batch must be >= 1");
  const int o = s_.obs_dim, h = s_.hidden, hh = s_.head_hidden;
  const bool bn = s_.batch_norm;
  TensorLayout& P = this->param_layout_;
  TensorLayout& B = this->buffer_layout_;

  const auto fc1w = P.Add("fc1.weight", {h, o}), fc1b = P.Add("fc1.bias", {h});
  std::size_t bn1g = 0, bn1b = 0, bn2g = 0, bn2b = 0, hg = 0, hb = 0;
  if (bn) bn1g = P.Add("bn1.weight", {h}), bn1b = P.Add("bn1.bias", {h});
  const auto fc2w = P.Add("fc2.weight", {h, h}), fc2b = P.Add("fc2.bias", {h});
  if (bn) bn2g = P.Add("bn2.weight", {h}), bn2b = P.Add("bn2.bias", {h});
  // The heads: steer's tensor directly followed by accel's (stacked).
  const auto hw = P.Add("steer.fc.weight", {hh, h});
  P.Add("accel.fc.weight", {hh, h}, /*align=*/false);
  const auto hbias = P.Add("steer.fc.bias", {hh});
  P.Add("accel.fc.bias", {hh}, false);
  if (bn) {
    hg = P.Add("steer.bn.weight", {hh});
    P.Add("accel.bn.weight", {hh}, false);
    hb = P.Add("steer.bn.bias", {hh});
    P.Add("accel.bn.bias", {hh}, false);
  }
  const auto osw = P.Add("steer.out.weight", {1, hh}), osb = P.Add("steer.out.bias", {1});
  const auto oaw = P.Add("accel.out.weight", {1, hh}), oab = P.Add("accel.out.bias", {1});
  std::size_t lsw = 0, lsb = 0, law = 0, lab = 0;
  if (s_.gaussian) {
    lsw = P.Add("steer.log_std.weight", {1, hh}), lsb = P.Add("steer.log_std.bias", {1});
    law = P.Add("accel.log_std.weight", {1, hh}), lab = P.Add("accel.log_std.bias", {1});
  }
  std::size_t rm1 = 0, rv1 = 0, rm2 = 0, rv2 = 0, rmh = 0, rvh = 0;
  if (bn) {
    rm1 = B.Add("bn1.running_mean", {h}), rv1 = B.Add("bn1.running_var", {h});
    rm2 = B.Add("bn2.running_mean", {h}), rv2 = B.Add("bn2.running_var", {h});
    rmh = B.Add("steer.bn.running_mean", {hh});
    B.Add("accel.bn.running_mean", {hh}, false);
    rvh = B.Add("steer.bn.running_var", {hh});
    B.Add("accel.bn.running_var", {hh}, false);
  }
  this->Allocate();

  T* p = this->params_.data();
  T* b = this->buffers_.data();
  auto dense = [&](int in, int out, std::size_t w, std::size_t bias) {
    return Dense<T>{in, out, p + w, p + bias, this->grad_at(w), this->grad_at(bias)};
  };
  auto norm = [&](int f, std::size_t gamma, std::size_t beta, std::size_t rm, std::size_t rv) {
    BatchNorm<T> n;
    n.features = f;
    n.gamma = p + gamma, n.beta = p + beta, n.dgamma = this->grad_at(gamma), n.dbeta = this->grad_at(beta);
    n.running_mean = b + rm, n.running_var = b + rv;
    return n;
  };
  fc1_ = dense(o, h, fc1w, fc1b);
  fc2_ = dense(h, h, fc2w, fc2b);
  heads_fc_ = dense(h, 2 * hh, hw, hbias);
  out_steer_ = dense(hh, 1, osw, osb);
  out_accel_ = dense(hh, 1, oaw, oab);
  if (s_.gaussian) {
    log_std_steer_ = dense(hh, 1, lsw, lsb);
    log_std_accel_ = dense(hh, 1, law, lab);
  }
  const int outputs = s_.gaussian ? 4 : 2;
  if (bn) {
    bn1_ = norm(h, bn1g, bn1b, rm1, rv1);
    bn2_ = norm(h, bn2g, bn2b, rm2, rv2);
    heads_bn_ = norm(2 * hh, hg, hb, rmh, rvh);
    bn1_c_.Resize(h, max_batch);
    bn2_c_.Resize(h, max_batch);
    heads_bn_c_.Resize(2 * hh, max_batch);
    InitBatchNorm(bn1_);
    InitBatchNorm(bn2_);
    InitBatchNorm(heads_bn_);
  }
  x_.setZero(o, max_batch);
  a1_.setZero(h, max_batch);
  a2_.setZero(h, max_batch);
  ah_.setZero(2 * hh, max_batch);
  if (bn) {
    y1_.setZero(h, max_batch);
    y2_.setZero(h, max_batch);
    yh_.setZero(2 * hh, max_batch);
  }
  out_.setZero(outputs, max_batch);
  if (!this->trainable_) return;
  g1_.setZero(h, max_batch);
  g2_.setZero(h, max_batch);
  gh_.setZero(2 * hh, max_batch);
  d_pre_.setZero(outputs, max_batch);
  d_obs_.setZero(o, max_batch);
}

template <typename T>
void Actor<T>::Init(Rng& rng) {
  InitDense(rng, fc1_, false);
  InitDense(rng, fc2_, false);
  // heads_fc_ is steer.fc then accel.fc, each drawn weight-then-bias.
  const int hh = s_.head_hidden, h = s_.hidden;
  for (int k = 0; k < 2; ++k) {
    const Dense<T> head{h, hh, heads_fc_.w + static_cast<std::size_t>(k) * hh * h, heads_fc_.b + k * hh,
                        nullptr, nullptr};
    InitDense(rng, head, false);
  }
  InitDense(rng, out_steer_, true);
  InitDense(rng, out_accel_, true);
  if (s_.gaussian) {
    InitDense(rng, log_std_steer_, true);
    InitDense(rng, log_std_accel_, true);
  }
  if (s_.batch_norm) {
    InitBatchNorm(bn1_);
    InitBatchNorm(bn2_);
    InitBatchNorm(heads_bn_);
  }
}

template <typename T>
void Actor<T>::Forward(const CMatRef<T>& obs, BnMode mode) {
  const Eigen::Index n = obs.cols();
  CheckBatch("actor", n, this->max_batch_);
  if (obs.rows() != s_.obs_dim) throw Error("actor: observation has the wrong size");
  const bool bn = s_.batch_norm;
  if (bn && mode == BnMode::kTrain && n < 2) throw Error("actor: BatchNorm training needs a batch of >= 2");
  last_mode_ = mode;
  const int hh = s_.head_hidden;
  auto norm = [&](const BatchNorm<T>& layer, BatchNormCache<T>& c, Mat<T>& a, Mat<T>& y) {
    if (mode == BnMode::kTrain)
      layer.ForwardTrain(a.leftCols(n), y.leftCols(n), c);
    else
      layer.ForwardEval(a.leftCols(n), y.leftCols(n), c);
  };
  Mat<T>& y1 = bn ? y1_ : a1_;
  Mat<T>& y2 = bn ? y2_ : a2_;
  Mat<T>& yh = bn ? yh_ : ah_;

  x_.leftCols(n) = obs;
  fc1_.ForwardRelu(x_.leftCols(n), a1_.leftCols(n));
  if (bn) norm(bn1_, bn1_c_, a1_, y1_);
  fc2_.ForwardRelu(y1.leftCols(n), a2_.leftCols(n));
  if (bn) norm(bn2_, bn2_c_, a2_, y2_);
  heads_fc_.ForwardRelu(y2.leftCols(n), ah_.leftCols(n));
  if (bn) norm(heads_bn_, heads_bn_c_, ah_, yh_);
  // Each head's FC1 (a row vector times its half of yh), then tanh.
  out_.row(0).head(n).noalias() = VecMap<T>(out_steer_.w, hh).transpose() * yh.topRows(hh).leftCols(n);
  out_.row(1).head(n).noalias() = VecMap<T>(out_accel_.w, hh).transpose() * yh.middleRows(hh, hh).leftCols(n);
  out_.row(0).head(n).array() += out_steer_.b[0];
  out_.row(1).head(n).array() += out_accel_.b[0];
  if (s_.gaussian) {  // log sigma heads; nothing squashed here
    out_.row(2).head(n).noalias() = VecMap<T>(log_std_steer_.w, hh).transpose() * yh.topRows(hh).leftCols(n);
    out_.row(3).head(n).noalias() = VecMap<T>(log_std_accel_.w, hh).transpose() * yh.middleRows(hh, hh).leftCols(n);
    out_.row(2).head(n).array() += log_std_steer_.b[0];
    out_.row(3).head(n).array() += log_std_accel_.b[0];
    return;
  }
  out_.leftCols(n) = out_.leftCols(n).array().tanh();
}

template <typename T>
void Actor<T>::Backward(const CMatRef<T>& d_out, bool want_obs_grad) {
  const Eigen::Index n = d_out.cols();
  CheckBatch("actor backward", n, this->max_batch_);
  if (!this->trainable_) throw Error("actor: Backward on a forward-only network");
  const bool bn = s_.batch_norm;
  if (bn && last_mode_ != BnMode::kTrain) throw Error("actor: Backward needs a training-mode Forward");
  const int hh = s_.head_hidden;
  Mat<T>& y1 = bn ? y1_ : a1_;
  Mat<T>& y2 = bn ? y2_ : a2_;
  Mat<T>& yh = bn ? yh_ : ah_;
  auto gh = gh_.leftCols(n);
  auto g2 = g2_.leftCols(n);
  auto g1 = g1_.leftCols(n);

  // tanh (not in the gaussian actor), then each head's FC1.
  if (s_.gaussian)
    d_pre_.leftCols(n) = d_out;
  else
    TanhBackward<T>(out_.leftCols(n), d_out, d_pre_.leftCols(n));
  const auto yh_s = yh.topRows(hh).leftCols(n);
  const auto yh_a = yh.middleRows(hh, hh).leftCols(n);
  VecMap<T>(out_steer_.dw, hh).noalias() = yh_s * d_pre_.row(0).head(n).transpose();
  VecMap<T>(out_accel_.dw, hh).noalias() = yh_a * d_pre_.row(1).head(n).transpose();
  out_steer_.db[0] = d_pre_.row(0).head(n).sum();
  out_accel_.db[0] = d_pre_.row(1).head(n).sum();
  gh.topRows(hh).noalias() = VecMap<T>(out_steer_.w, hh) * d_pre_.row(0).head(n);
  gh.bottomRows(hh).noalias() = VecMap<T>(out_accel_.w, hh) * d_pre_.row(1).head(n);
  if (s_.gaussian) {
    VecMap<T>(log_std_steer_.dw, hh).noalias() = yh_s * d_pre_.row(2).head(n).transpose();
    VecMap<T>(log_std_accel_.dw, hh).noalias() = yh_a * d_pre_.row(3).head(n).transpose();
    log_std_steer_.db[0] = d_pre_.row(2).head(n).sum();
    log_std_accel_.db[0] = d_pre_.row(3).head(n).sum();
    gh.topRows(hh).noalias() += VecMap<T>(log_std_steer_.w, hh) * d_pre_.row(2).head(n);
    gh.bottomRows(hh).noalias() += VecMap<T>(log_std_accel_.w, hh) * d_pre_.row(3).head(n);
  }
  // Heads: BN, ReLU, FC (stacked).
  if (bn) heads_bn_.Backward(gh, gh, heads_bn_c_);
  ReluBackward<T>(ah_.leftCols(n), gh, gh);
  heads_fc_.BackwardParams(y2.leftCols(n), gh);
  heads_fc_.BackwardInput(gh, g2);
  // Trunk layer 2.
  if (bn) bn2_.Backward(g2, g2, bn2_c_);
  ReluBackward<T>(a2_.leftCols(n), g2, g2);
  fc2_.BackwardParams(y1.leftCols(n), g2);
  fc2_.BackwardInput(g2, g1);
  // Trunk layer 1.
  if (bn) bn1_.Backward(g1, g1, bn1_c_);
  ReluBackward<T>(a1_.leftCols(n), g1, g1);
  fc1_.BackwardParams(x_.leftCols(n), g1);
  if (want_obs_grad) fc1_.BackwardInput(g1, d_obs_.leftCols(n));
}

// ---------------------------------------------------------------- Critic

template <typename T>
Critic<T>::Critic(const CriticSettings& settings, int max_batch, Trainability t)
    : Network<T>(max_batch, t), s_(settings) {
  const std::string err = s_.Validate();
  if (!err.empty()) throw Error(err);
  if (max_batch < 1) throw Error("critic: max_batch must be >= 1");
  const int in = s_.obs_dim + s_.action_dim, h = s_.hidden;
  TensorLayout& P = this->param_layout_;
  const auto w1 = P.Add("fc1.weight", {h, in}), b1 = P.Add("fc1.bias", {h});
  const auto w2 = P.Add("fc2.weight", {h, h}), b2 = P.Add("fc2.bias", {h});
  const auto w3 = P.Add("fc3.weight", {h, h}), b3 = P.Add("fc3.bias", {h});
  const auto w4 = P.Add("out.weight", {1, h}), b4 = P.Add("out.bias", {1});
  this->Allocate();
  T* p = this->params_.data();
  auto dense = [&](int i, int o, std::size_t w, std::size_t b) {
    return Dense<T>{i, o, p + w, p + b, this->grad_at(w), this->grad_at(b)};
  };
  fc1_ = dense(in, h, w1, b1);
  fc2_ = dense(h, h, w2, b2);
  fc3_ = dense(h, h, w3, b3);
  out_ = dense(h, 1, w4, b4);
  in_.setZero(in, max_batch);
  h1_.setZero(h, max_batch);
  h2_.setZero(h, max_batch);
  h3_.setZero(h, max_batch);
  q_.setZero(1, max_batch);
  if (!this->trainable_) return;
  g1_.setZero(h, max_batch);
  g2_.setZero(h, max_batch);
  d_in_.setZero(in, max_batch);
  d_obs_.setZero(s_.obs_dim, max_batch);
  d_action_.setZero(s_.action_dim, max_batch);
}

template <typename T>
void Critic<T>::Init(Rng& rng) {
  InitDense(rng, fc1_, false);
  InitDense(rng, fc2_, false);
  InitDense(rng, fc3_, false);
  InitDense(rng, out_, true);
}

template <typename T>
void Critic<T>::Forward(const CMatRef<T>& obs, const CMatRef<T>& action) {
  const Eigen::Index n = obs.cols();
  CheckBatch("critic", n, this->max_batch_);
  if (obs.rows() != s_.obs_dim || action.rows() != s_.action_dim || action.cols() != n)
    throw Error("critic: observation or action has the wrong size");
  ConcatForward<T>(obs, action, in_.leftCols(n));
  fc1_.ForwardRelu(in_.leftCols(n), h1_.leftCols(n));
  fc2_.ForwardRelu(h1_.leftCols(n), h2_.leftCols(n));
  fc3_.ForwardRelu(h2_.leftCols(n), h3_.leftCols(n));
  q_.row(0).head(n).noalias() = VecMap<T>(out_.w, s_.hidden).transpose() * h3_.leftCols(n);
  q_.row(0).head(n).array() += out_.b[0];
}

template <typename T>
void Critic<T>::Backward(const CMatRef<T>& d_q, Grads which) {
  const Eigen::Index n = d_q.cols();
  CheckBatch("critic backward", n, this->max_batch_);
  if (!this->trainable_) throw Error("critic: Backward on a forward-only network");
  const int h = s_.hidden;
  auto g1 = g1_.leftCols(n);
  auto g2 = g2_.leftCols(n);
  if (which.params) {
    VecMap<T>(out_.dw, h).noalias() = h3_.leftCols(n) * d_q.transpose();
    out_.db[0] = d_q.sum();
  }
  g1.noalias() = VecMap<T>(out_.w, h) * d_q;
  ReluBackward<T>(h3_.leftCols(n), g1, g1);
  if (which.params) fc3_.BackwardParams(h2_.leftCols(n), g1);
  fc3_.BackwardInput(g1, g2);
  ReluBackward<T>(h2_.leftCols(n), g2, g2);
  if (which.params) fc2_.BackwardParams(h1_.leftCols(n), g2);
  fc2_.BackwardInput(g2, g1);
  ReluBackward<T>(h1_.leftCols(n), g1, g1);
  if (which.params) fc1_.BackwardParams(in_.leftCols(n), g1);
  if (which.obs) {
    fc1_.BackwardInput(g1, d_in_.leftCols(n));
    ConcatBackward<T>(d_in_.leftCols(n), d_obs_.leftCols(n), d_action_.leftCols(n));
  } else if (which.action) {
    // Only the action rows of the input gradient: W1[:, obs_dim:]^T g1.
    d_action_.leftCols(n).noalias() = fc1_.W().rightCols(s_.action_dim).transpose() * g1;
  }
}

template class Network<float>;
template class Network<double>;
template class Actor<float>;
template class Actor<double>;
template class Critic<float>;
template class Critic<double>;

}  // namespace pf::nn
