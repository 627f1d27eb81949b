// The layers of the networks: dense (Linear), ReLU, tanh, BatchNorm1d and
// row concatenation, each with an explicit forward and backward pass.
//
// Activations are column-major `features x batch` matrices (one column per
// sample). A layer object is only a view: its parameters and gradients live
// in the owning network's flat arrays (nn/tensor.h) and its per-batch caches
// in the network's preallocated workspace, so no call here allocates
// (results are written into caller-provided blocks with `.noalias()`).
//
// Semantics are PyTorch's:
//   Dense:      y = W x + b, W is [out, in] row-major (torch.nn.Linear).
//   ReLU:       y = max(x, 0); the gradient at x = 0 is 0.
//   Tanh:       y = tanh(x).
//   BatchNorm:  torch.nn.BatchNorm1d(eps=1e-5, momentum=0.1). Training:
//               normalise with the batch mean and the biased batch variance,
//               then running_mean <- (1-m) running_mean + m mean and
//               running_var <- (1-m) running_var + m var * n/(n-1)
//               (unbiased). Evaluation: normalise with the running stats.
//   Concat:     out = [a; b] stacked along features.
#pragma once

#include <cmath>

#include "nn/tensor.h"

namespace pf::nn {

template <typename T>
struct Dense {
  int in = 0, out = 0;
  T* w = nullptr;   // [out, in] row-major
  T* b = nullptr;   // [out]
  T* dw = nullptr;  // gradients, same layout
  T* db = nullptr;

  RowMatMap<T> W() const { return {w, out, in}; }
  VecMap<T> B() const { return {b, out}; }
  RowMatMap<T> dW() const { return {dw, out, in}; }
  VecMap<T> dB() const { return {db, out}; }

  // y = W x + b.
  void Forward(const CMatRef<T>& x, MatRef<T> y) const {
    y.noalias() = W() * x;
    y.colwise() += B();
  }
  // y = max(W x + b, 0): dense followed by ReLU in one pass over y.
  void ForwardRelu(const CMatRef<T>& x, MatRef<T> y) const {
    y.noalias() = W() * x;
    y = (y.colwise() + B()).cwiseMax(T(0));
  }
  // Parameter gradients from the layer input x and the output gradient dy:
  // dW = dy x^T, db = sum over the batch of dy. Overwrites (no accumulation).
  void BackwardParams(const CMatRef<T>& x, const CMatRef<T>& dy) const {
    dW().noalias() = dy * x.transpose();
    dB().noalias() = dy.rowwise().sum();
  }
  // Input gradient dx = W^T dy.
  void BackwardInput(const CMatRef<T>& dy, MatRef<T> dx) const { dx.noalias() = W().transpose() * dy; }
};

// ReLU backward from its output y (y > 0 exactly where x > 0); dx may be dy.
template <typename T>
void ReluBackward(const CMatRef<T>& y, const CMatRef<T>& dy, MatRef<T> dx) {
  dx = (y.array() > T(0)).select(dy.array(), T(0));
}
template <typename T>
void ReluForward(const CMatRef<T>& x, MatRef<T> y) {
  y = x.cwiseMax(T(0));
}

template <typename T>
void TanhForward(const CMatRef<T>& x, MatRef<T> y) {
  y = x.array().tanh();
}
// tanh backward from its output y; dx may be dy.
template <typename T>
void TanhBackward(const CMatRef<T>& y, const CMatRef<T>& dy, MatRef<T> dx) {
  dx = dy.array() * (T(1) - y.array().square());
}

// out = [a; b] (rows of a, then rows of b).
template <typename T>
void ConcatForward(const CMatRef<T>& a, const CMatRef<T>& b, MatRef<T> out) {
  out.topRows(a.rows()) = a;
  out.bottomRows(b.rows()) = b;
}
// Splits the gradient of [a; b] into da and db.
template <typename T>
void ConcatBackward(const CMatRef<T>& dout, MatRef<T> da, MatRef<T> db) {
  da = dout.topRows(da.rows());
  db = dout.bottomRows(db.rows());
}

// Per-batch values a BatchNorm keeps between its forward and backward passes
// (training mode), sized once for the network's maximum batch.
template <typename T>
struct BatchNormCache {
  Vec<T> mean, var, invstd;  // [features]
  Vec<T> scale, shift;       // evaluation mode: y = x * scale + shift
  Mat<T> xhat;               // [features, max_batch] normalised input
  void Resize(int features, int max_batch) {
    mean.setZero(features);
    var.setZero(features);
    invstd.setZero(features);
    scale.setZero(features);
    shift.setZero(features);
    xhat.setZero(features, max_batch);
  }
};

template <typename T>
struct BatchNorm {
  int features = 0;
  T* gamma = nullptr;  // "weight", starts at 1
  T* beta = nullptr;   // "bias", starts at 0
  T* dgamma = nullptr;
  T* dbeta = nullptr;
  T* running_mean = nullptr;  // starts at 0
  T* running_var = nullptr;   // starts at 1
  double momentum = 0.1;
  double eps = 1e-5;

  VecMap<T> Gamma() const { return {gamma, features}; }
  VecMap<T> Beta() const { return {beta, features}; }
  VecMap<T> RunningMean() const { return {running_mean, features}; }
  VecMap<T> RunningVar() const { return {running_var, features}; }

  // Training mode: batch statistics (needs a batch of at least 2); updates
  // the running statistics; y may be x.
  void ForwardTrain(const CMatRef<T>& x, MatRef<T> y, BatchNormCache<T>& c) const {
    const Eigen::Index n = x.cols();
    auto xhat = c.xhat.leftCols(n);
    c.mean.noalias() = x.rowwise().sum() / T(n);
    xhat = x.colwise() - c.mean;
    c.var.noalias() = xhat.array().square().matrix().rowwise().sum() / T(n);
    c.invstd = (c.var.array() + T(eps)).sqrt().inverse();
    xhat = xhat.array().colwise() * c.invstd.array();
    y = (xhat.array().colwise() * Gamma().array()).colwise() + Beta().array();
    const T m = T(momentum);
    RunningMean() = (T(1) - m) * RunningMean() + m * c.mean;
    RunningVar() = (T(1) - m) * RunningVar() + (m * T(n) / T(n - 1)) * c.var;
  }
  // Evaluation mode: running statistics; y may be x.
  void ForwardEval(const CMatRef<T>& x, MatRef<T> y, BatchNormCache<T>& c) const {
    c.scale = Gamma().array() / (RunningVar().array() + T(eps)).sqrt();
    c.shift = Beta().array() - RunningMean().array() * c.scale.array();
    y = (x.array().colwise() * c.scale.array()).colwise() + c.shift.array();
  }
  // Backward of ForwardTrain: writes dgamma, dbeta and dx (dx may be dy).
  //   dx = gamma * invstd / n * (n dy - sum(dy) - xhat * sum(dy * xhat))
  void Backward(const CMatRef<T>& dy, MatRef<T> dx, BatchNormCache<T>& c) const {
    const Eigen::Index n = dy.cols();
    const auto xhat = c.xhat.leftCols(n);
    VecMap<T> dg(dgamma, features), db(dbeta, features);
    db.noalias() = dy.rowwise().sum();
    dg.noalias() = (dy.array() * xhat.array()).matrix().rowwise().sum();
    c.scale = Gamma().array() * c.invstd.array() / T(n);  // reused as a temporary
    dx = ((T(n) * dy.array() - xhat.array().colwise() * dg.array()).colwise() - db.array()).colwise() *
         c.scale.array();
  }
};

}  // namespace pf::nn
