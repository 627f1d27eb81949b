// Gradient checks (double, central differences) of every layer, plus the
// forward semantics of BatchNorm against its definition.
#include "nn/layers.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/rng.h"
#include "support/grad_check.h"

namespace pf::nn {
namespace {

using testing::ExpectGradient;
using M = Mat<double>;
using V = Vec<double>;

M RandomMat(Rng& rng, int r, int c, double lo = -1, double hi = 1) {
  M m(r, c);
  for (int j = 0; j < c; ++j)
    for (int i = 0; i < r; ++i) m(i, j) = rng.Uniform(lo, hi);
  return m;
}

TEST(Layers, DenseGradients) {
  Rng rng(1);
  const int in = 5, out = 3, n = 4;
  RowMat<double> W = RandomMat(rng, out, in);
  V b = RandomMat(rng, out, 1);
  RowMat<double> dW(out, in);
  V db(out);
  Dense<double> d{in, out, W.data(), b.data(), dW.data(), db.data()};
  M x = RandomMat(rng, in, n), R = RandomMat(rng, out, n), y(out, n), dx(in, n);
  auto loss = [&] {
    d.Forward(x, y);
    return (R.array() * y.array()).sum();
  };
  loss();
  // Forward is W x + b.
  EXPECT_NEAR((y - ((W * x).colwise() + b)).norm(), 0.0, 1e-14);
  d.BackwardParams(x, R);
  d.BackwardInput(R, dx);
  ExpectGradient(loss, W.data(), dW.data(), W.size(), "dW");
  ExpectGradient(loss, b.data(), db.data(), b.size(), "db");
  ExpectGradient(loss, x.data(), dx.data(), x.size(), "dx");
}

TEST(Layers, DenseReluGradients) {
  Rng rng(2);
  const int in = 6, out = 5, n = 7;
  RowMat<double> W = RandomMat(rng, out, in);
  V b = RandomMat(rng, out, 1);
  RowMat<double> dW(out, in);
  V db(out);
  Dense<double> d{in, out, W.data(), b.data(), dW.data(), db.data()};
  M x = RandomMat(rng, in, n), R = RandomMat(rng, out, n), y(out, n), dz(out, n), dx(in, n);
  auto loss = [&] {
    d.ForwardRelu(x, y);
    return (R.array() * y.array()).sum();
  };
  loss();
  EXPECT_NEAR((y - ((W * x).colwise() + b).cwiseMax(0.0)).norm(), 0.0, 1e-14);
  EXPECT_GT((y.array() == 0).count(), 0);  // some units are off: the mask matters
  ReluBackward<double>(y, R, dz);
  d.BackwardParams(x, dz);
  d.BackwardInput(dz, dx);
  ExpectGradient(loss, W.data(), dW.data(), W.size(), "dW");
  ExpectGradient(loss, b.data(), db.data(), b.size(), "db");
  ExpectGradient(loss, x.data(), dx.data(), x.size(), "dx");
}

TEST(Layers, ReluGradient) {
  Rng rng(3);
  M x = RandomMat(rng, 4, 6), R = RandomMat(rng, 4, 6), y(4, 6), dx(4, 6);
  for (int i = 0; i < x.size(); ++i)  // keep away from the kink
    if (std::abs(x(i)) < 0.05) x(i) = 0.5;
  auto loss = [&] {
    ReluForward<double>(x, y);
    return (R.array() * y.array()).sum();
  };
  loss();
  ReluBackward<double>(y, R, dx);
  ExpectGradient(loss, x.data(), dx.data(), x.size(), "relu dx");
}

TEST(Layers, TanhGradient) {
  Rng rng(4);
  M x = RandomMat(rng, 3, 5, -2, 2), R = RandomMat(rng, 3, 5), y(3, 5), dx(3, 5);
  auto loss = [&] {
    TanhForward<double>(x, y);
    return (R.array() * y.array()).sum();
  };
  loss();
  EXPECT_NEAR(y(1, 2), std::tanh(x(1, 2)), 1e-15);
  TanhBackward<double>(y, R, dx);
  ExpectGradient(loss, x.data(), dx.data(), x.size(), "tanh dx");
}

TEST(Layers, ConcatGradient) {
  Rng rng(5);
  M a = RandomMat(rng, 3, 4), b = RandomMat(rng, 2, 4), R = RandomMat(rng, 5, 4), out(5, 4);
  M da(3, 4), db(2, 4);
  auto loss = [&] {
    ConcatForward<double>(a, b, out);
    return (R.array() * out.array()).sum();
  };
  loss();
  EXPECT_EQ(out(4, 3), b(1, 3));
  EXPECT_EQ(out(0, 2), a(0, 2));
  ConcatBackward<double>(R, da, db);
  ExpectGradient(loss, a.data(), da.data(), a.size(), "concat da");
  ExpectGradient(loss, b.data(), db.data(), b.size(), "concat db");
}

struct BnFixture {
  int f, n;
  V gamma, beta, dgamma, dbeta, rm, rv;
  BatchNorm<double> bn;
  BatchNormCache<double> cache;
  BnFixture(Rng& rng, int features, int batch) : f(features), n(batch) {
    gamma = RandomMat(rng, f, 1, 0.5, 1.5);
    beta = RandomMat(rng, f, 1);
    dgamma.setZero(f);
    dbeta.setZero(f);
    rm = RandomMat(rng, f, 1);
    rv = RandomMat(rng, f, 1, 0.5, 2);
    bn.features = f;
    bn.gamma = gamma.data(), bn.beta = beta.data(), bn.dgamma = dgamma.data(), bn.dbeta = dbeta.data();
    bn.running_mean = rm.data(), bn.running_var = rv.data();
    cache.Resize(f, n);
  }
};

TEST(Layers, BatchNormTrainForwardMatchesDefinition) {
  Rng rng(6);
  BnFixture t(rng, 4, 5);
  M x = RandomMat(rng, 4, 5, -3, 3), y(4, 5);
  const V rm0 = t.rm, rv0 = t.rv;
  t.bn.ForwardTrain(x, y, t.cache);
  for (int i = 0; i < 4; ++i) {
    const double mean = x.row(i).mean();
    const double var_biased = (x.row(i).array() - mean).square().sum() / 5;
    const double var_unbiased = (x.row(i).array() - mean).square().sum() / 4;
    for (int j = 0; j < 5; ++j)
      EXPECT_NEAR(y(i, j), t.gamma(i) * (x(i, j) - mean) / std::sqrt(var_biased + 1e-5) + t.beta(i), 1e-13);
    EXPECT_NEAR(t.rm(i), 0.9 * rm0(i) + 0.1 * mean, 1e-15);
    EXPECT_NEAR(t.rv(i), 0.9 * rv0(i) + 0.1 * var_unbiased, 1e-14);
  }
}

TEST(Layers, BatchNormEvalUsesRunningStats) {
  Rng rng(7);
  BnFixture t(rng, 3, 1);
  M x = RandomMat(rng, 3, 1), y(3, 1);
  t.bn.ForwardEval(x, y, t.cache);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(y(i, 0), t.gamma(i) * (x(i, 0) - t.rm(i)) / std::sqrt(t.rv(i) + 1e-5) + t.beta(i), 1e-14);
}

TEST(Layers, BatchNormTrainGradients) {
  Rng rng(8);
  BnFixture t(rng, 5, 6);
  M x = RandomMat(rng, 5, 6, -2, 2), R = RandomMat(rng, 5, 6), y(5, 6), dx(5, 6);
  auto loss = [&] {
    t.bn.ForwardTrain(x, y, t.cache);
    return (R.array() * y.array()).sum();
  };
  loss();
  t.bn.Backward(R, dx, t.cache);
  ExpectGradient(loss, x.data(), dx.data(), x.size(), "bn dx");
  ExpectGradient(loss, t.gamma.data(), t.dgamma.data(), t.f, "bn dgamma");
  ExpectGradient(loss, t.beta.data(), t.dbeta.data(), t.f, "bn dbeta");
  // In place (dx == dy), as the networks use it.
  M g = R;
  t.bn.ForwardTrain(x, y, t.cache);
  t.bn.Backward(g, g, t.cache);
  EXPECT_NEAR((g - dx).norm(), 0.0, 1e-14);
}

}  // namespace
}  // namespace pf::nn
