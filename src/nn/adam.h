// Adam with torch.optim.Adam's semantics (amsgrad off, maximize off), over
// one flat parameter array (a network's params(), see nn/tensor.h). Per step:
//   t += 1
//   g  = grad + weight_decay * param          (L2, as torch's weight_decay)
//   m  = beta1 m + (1 - beta1) g
//   v  = beta2 v + (1 - beta2) g^2
//   step_size = lr / (1 - beta1^t)
//   denom = sqrt(v) / sqrt(1 - beta2^t) + eps
//   param -= step_size * m / denom
// The bias corrections are computed once per step in double, as torch does
// in Python. m and v ("exp_avg", "exp_avg_sq") share the parameter layout,
// and one step count serves all tensors (they always step together).
#pragma once

#include <cmath>
#include <cstdint>

#include "nn/tensor.h"

namespace pf::nn {

struct AdamParams {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;
};

template <typename T>
class Adam {
 public:
  Adam(std::size_t size, const AdamParams& p) : p_(p) {
    m_.setZero(static_cast<Eigen::Index>(size));
    v_.setZero(static_cast<Eigen::Index>(size));
  }

  void Step(T* param, const T* grad) {
    ++step_;
    const double bc1 = 1.0 - std::pow(p_.beta1, static_cast<double>(step_));
    const double bc2 = 1.0 - std::pow(p_.beta2, static_cast<double>(step_));
    const T step_size = static_cast<T>(p_.lr / bc1);
    const T bc2_sqrt = static_cast<T>(std::sqrt(bc2));
    const T b1 = static_cast<T>(p_.beta1), b2 = static_cast<T>(p_.beta2);
    const T eps = static_cast<T>(p_.eps), wd = static_cast<T>(p_.weight_decay);
    const Eigen::Index n = m_.size();
    VecMap<T> w(param, n);
    const Eigen::Map<const Vec<T>> g0(grad, n);
    if (wd != T(0)) {
      // A lazy expression: m and v read w before w is updated below.
      Step(w, g0 + wd * w, step_size, bc2_sqrt, b1, b2, eps);
    } else {
      Step(w, g0, step_size, bc2_sqrt, b1, b2, eps);
    }
  }

  void set_lr(double lr) { p_.lr = lr; }
  const AdamParams& params() const { return p_; }
  std::int64_t step_count() const { return step_; }
  void set_step_count(std::int64_t s) { step_ = s; }
  Vec<T>& exp_avg() { return m_; }
  Vec<T>& exp_avg_sq() { return v_; }
  const Vec<T>& exp_avg() const { return m_; }
  const Vec<T>& exp_avg_sq() const { return v_; }

 private:
  template <typename G>
  void Step(VecMap<T>& w, const G& g, T step_size, T bc2_sqrt, T b1, T b2, T eps) {
    m_ = b1 * m_ + (T(1) - b1) * g;
    v_ = b2 * v_ + (T(1) - b2) * g.cwiseAbs2();
    w.array() -= step_size * m_.array() / (v_.array().sqrt() / bc2_sqrt + eps);
  }

  AdamParams p_;
  Vec<T> m_, v_;
  std::int64_t step_ = 0;
};

}  // namespace pf::nn
