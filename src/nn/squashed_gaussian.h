// SAC's squashed Gaussian policy head (docs/algorithms.md), on the raw
// output of a gaussian Actor ([mean; raw log sigma], 4 x n) and a given
// standard-normal noise eps (2 x n), per sample j and action dimension i:
//   log_std = lo + (hi - lo) (tanh(raw_i) + 1) / 2     (smoothly in [lo, hi])
//   u       = mean_i + exp(log_std) eps_i              (reparameterised sample)
//   a_i     = tanh(u)                                  (squashed into (-1, 1))
//   log_prob_j = sum_i [ -eps_i^2 / 2 - log_std - log(2 pi) / 2
//                        - log(1 - a_i^2 + 1e-6) ]     (change of variables)
// The 1e-6 keeps the tanh correction finite where a saturates (the usual
// form, e.g. CleanRL's and Stable-Baselines3's). Backward takes dL/da and
// dL/dlog_prob and writes dL/draw, through both the sample and the density.
// Preallocated for max_batch columns; allocates nothing after construction.
#pragma once

#include <cmath>

#include "nn/tensor.h"

namespace pf::nn {

template <typename T>
class SquashedGaussian {
 public:
  static constexpr double kTanhEps = 1e-6;

  SquashedGaussian(int max_batch, double log_std_min, double log_std_max)
      : lo_(static_cast<T>(log_std_min)), hi_(static_cast<T>(log_std_max)) {
    for (Mat<T>* m : {&t_, &log_std_, &std_, &eps_, &action_}) m->setZero(2, max_batch);
    log_prob_.setZero(1, max_batch);
  }

  void Forward(const CMatRef<T>& raw, const CMatRef<T>& eps) {
    const Eigen::Index n = raw.cols();
    t_.leftCols(n) = raw.bottomRows(2).array().tanh();
    log_std_.leftCols(n) = lo_ + T(0.5) * (hi_ - lo_) * (t_.leftCols(n).array() + T(1));
    std_.leftCols(n) = log_std_.leftCols(n).array().exp();
    eps_.leftCols(n) = eps;
    action_.leftCols(n) = (raw.topRows(2).array() + std_.leftCols(n).array() * eps.array()).tanh();
    const T half_log_2pi = static_cast<T>(0.5 * std::log(2.0 * M_PI));
    log_prob_.leftCols(n) =
        (T(-0.5) * eps.array().square() - log_std_.leftCols(n).array() - half_log_2pi -
         (T(1) - action_.leftCols(n).array().square() + T(kTanhEps)).log())
            .colwise()
            .sum();
  }

  // After Forward with the same n: d_raw = dL/draw for L with the given
  // dL/daction (2 x n) and dL/dlog_prob (1 x n). d_raw may not alias them.
  void Backward(const CMatRef<T>& d_action, const CMatRef<T>& d_log_prob, MatRef<T> d_raw) const {
    const Eigen::Index n = d_action.cols();
    const auto a = action_.leftCols(n).array();
    const auto one_minus_a2 = T(1) - a.square();
    const auto dlp = d_log_prob.array().replicate(2, 1);
    // dL/da including -log(1 - a^2 + eps): d/da = -(-2a / (1 - a^2 + eps)).
    const auto g_a = d_action.array() + dlp * (T(2) * a / (one_minus_a2 + T(kTanhEps)));
    const auto g_u = g_a * one_minus_a2;
    d_raw.topRows(2) = g_u;
    // u depends on log_std through exp(log_std) eps; the density through -log_std.
    const auto g_log_std = g_u * std_.leftCols(n).array() * eps_.leftCols(n).array() - dlp;
    d_raw.bottomRows(2) = g_log_std * (T(0.5) * (hi_ - lo_)) * (T(1) - t_.leftCols(n).array().square());
  }

  ConstCols<T> action(Eigen::Index n) const { return action_.leftCols(n); }
  ConstCols<T> log_prob(Eigen::Index n) const { return log_prob_.leftCols(n); }

 private:
  T lo_, hi_;
  Mat<T> t_, log_std_, std_, eps_, action_, log_prob_;
};

}  // namespace pf::nn
