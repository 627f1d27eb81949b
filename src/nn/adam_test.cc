// Adam against steps computed by hand (40-digit decimal arithmetic of the
// torch.optim.Adam formulas, see nn/adam.h).
#include "nn/adam.h"

#include <gtest/gtest.h>

namespace pf::nn {
namespace {

TEST(Adam, TwoStepsMatchHandComputation) {
  Adam<double> adam(1, AdamParams{0.1});
  double p = 1.0, g = 0.5;
  adam.Step(&p, &g);
  EXPECT_NEAR(p, 0.90000000199999996000000079999998, 1e-15);
  EXPECT_NEAR(adam.exp_avg()(0), 0.05, 1e-16);
  EXPECT_NEAR(adam.exp_avg_sq()(0), 0.00025, 1e-18);
  g = -1.0;
  adam.Step(&p, &g);
  EXPECT_NEAR(p, 0.93661035424056560281073769126803, 1e-15);
  EXPECT_NEAR(adam.exp_avg()(0), -0.055, 1e-16);
  EXPECT_NEAR(adam.exp_avg_sq()(0), 0.00124975, 1e-17);
  EXPECT_EQ(adam.step_count(), 2);
}

TEST(Adam, WeightDecayIsL2OnTheGradient) {
  Adam<double> adam(1, AdamParams{0.1, 0.9, 0.999, 1e-8, 0.1});
  double p = 1.0, g = 0.5;
  adam.Step(&p, &g);
  EXPECT_NEAR(p, 0.90000000166666663888888935185184, 1e-15);
  g = -1.0;
  adam.Step(&p, &g);
  EXPECT_NEAR(p, 0.92526351944560639368434562624022, 1e-15);
  EXPECT_NEAR(adam.exp_avg()(0), -0.036999999983333333611111106481, 1e-16);
}

TEST(Adam, ElementwiseOverFlatArraysAndFloat) {
  // The same two scalar problems side by side in one flat float array.
  Adam<float> adam(2, AdamParams{0.1});
  float p[2] = {1.0f, 1.0f}, g[2] = {0.5f, 0.5f};
  adam.Step(p, g);
  g[0] = g[1] = -1.0f;
  adam.Step(p, g);
  EXPECT_NEAR(p[0], 0.9366103542, 1e-6);
  EXPECT_EQ(p[0], p[1]);
  adam.set_lr(0.0);  // lr applies per step
  adam.Step(p, g);
  EXPECT_NEAR(p[0], 0.9366103542, 1e-6);
}

}  // namespace
}  // namespace pf::nn
