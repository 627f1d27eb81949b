// The squashed Gaussian head: the log-prob against its definition computed
// independently, and finite-difference checks of the gradient through the
// squashing, the reparameterised sample and the log-prob (tanh correction
// included), also where the tanh saturates.
#include "nn/squashed_gaussian.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/rng.h"
#include "support/grad_check.h"

namespace pf::nn {
namespace {

using M = Mat<double>;

M RandomMat(Rng& rng, int r, int c, double lo, double hi) {
  M m(r, c);
  for (int i = 0; i < m.size(); ++i) m(i) = rng.Uniform(lo, hi);
  return m;
}

TEST(SquashedGaussian, LogProbIsTheChangeOfVariablesOfTheGaussian) {
  const int n = 6;
  const double lo = -5, hi = 2;
  Rng rng(1);
  const M raw = RandomMat(rng, 4, n, -2, 2);
  M eps(2, n);
  for (int i = 0; i < eps.size(); ++i) eps(i) = rng.Normal();
  SquashedGaussian<double> head(n, lo, hi);
  head.Forward(raw, eps);
  for (int j = 0; j < n; ++j) {
    double want = 0;
    for (int i = 0; i < 2; ++i) {
      const double log_std = lo + 0.5 * (hi - lo) * (std::tanh(raw(2 + i, j)) + 1);
      const double sigma = std::exp(log_std);
      const double u = raw(i, j) + sigma * eps(i, j);
      const double a = std::tanh(u);
      EXPECT_NEAR(head.action(n)(i, j), a, 1e-15);
      // log N(u; mean, sigma^2) written out, then the Jacobian of tanh.
      const double z = (u - raw(i, j)) / sigma;
      want += -0.5 * z * z - std::log(sigma * std::sqrt(2 * M_PI)) - std::log(1 - a * a + 1e-6);
    }
    EXPECT_NEAR(head.log_prob(n)(0, j), want, 1e-12) << j;
  }
}

// Means in [mean_lo, mean_hi], raw log sigmas in [-2, 1.5]; central
// differences with step h, relative tolerance tol.
void CheckGradient(double mean_lo, double mean_hi, std::uint64_t seed, double h = 1e-6, double tol = 1e-6) {
  const int n = 5;
  Rng rng(seed);
  M raw(4, n);
  raw.topRows(2) = RandomMat(rng, 2, n, mean_lo, mean_hi);
  raw.bottomRows(2) = RandomMat(rng, 2, n, -2, 1.5);
  M eps(2, n);
  for (int i = 0; i < eps.size(); ++i) eps(i) = rng.Normal();
  const M w_action = RandomMat(rng, 2, n, -1, 1), w_log_prob = RandomMat(rng, 1, n, -1, 1);
  SquashedGaussian<double> head(n, -5, 2);
  auto loss = [&] {
    head.Forward(raw, eps);
    return (w_action.array() * head.action(n).array()).sum() + (w_log_prob.array() * head.log_prob(n).array()).sum();
  };
  loss();
  M d_raw(4, n);
  head.Backward(w_action, w_log_prob, d_raw);
  testing::ExpectGradient(loss, raw.data(), d_raw.data(), raw.size(), "d_raw", tol, 1, h);
}

TEST(SquashedGaussian, GradientMatchesFiniteDifferences) { CheckGradient(-1.5, 1.5, 2); }

// Means of 2 to 3 in size: a within 1e-2 of +-1 and closer (1 - a^2 down
// to 1e-7, below the 1e-6 of the correction), where its gradient turns.
// There 1 - a^2 carries an absolute rounding error of 1e-16, which a step
// of 1e-6 turns into a relative 1e-5 in the quotient; a step of 3e-5 keeps
// both that and the truncation error below 1e-6 (checked against steps of
// 1e-3 ... 1e-7 on such a case).
TEST(SquashedGaussian, GradientMatchesFiniteDifferencesNearSaturation) {
  CheckGradient(2.0, 3.0, 3, 3e-5, 2e-6);
  CheckGradient(-3.0, -2.0, 4, 3e-5, 2e-6);
}

}  // namespace
}  // namespace pf::nn
