// SAC learner: whole update steps against a PyTorch float64 reference
// (tests/pytorch/sac_step_ref.py, the Gaussian noise fed in identically),
// with and without the learned temperature; the exported policy is the
// mean heads alone; sampled exploration stays in bounds and follows the
// rng. What every learner promises is tested for each in
// learner_contract_test.cc.
#include "agent/sac_learner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "support/reference_test_support.h"
#include "nn/policy.h"

namespace pf {
namespace {

using testing::FilledBuffer;
using testing::Record;
using testing::ReferenceStepParams;

void RunSacReference(const LearnerParams& p, const NetworkShape& shape, int steps, std::uint64_t seed) {
  if (!testing::TorchAvailable()) GTEST_SKIP() << "/usr/bin/python3 cannot import torch; PyTorch reference skipped";
  SacLearnerT<double> learner(p, shape, seed);
  Rng rng(seed + 1);
  std::vector<std::pair<std::string, Record>> in = testing::ReferenceInput(
      learner, p, shape, steps,
      {p.sac.autotune ? 1.0 : 0.0, p.sac.target_entropy, p.sac.log_std_min, p.sac.log_std_max}, rng);
  std::vector<ReplayBatchT<double>> batches;
  std::vector<nn::Mat<double>> eps_next, eps;
  for (int k = 0; k < steps; ++k) {
    batches.push_back(testing::RandomBatch(rng, shape.obs_dim, p.batch_size));
    nn::Mat<double> e1(2, p.batch_size), e2(2, p.batch_size);
    for (int i = 0; i < e1.size(); ++i) e1(i) = rng.Normal(), e2(i) = rng.Normal();
    eps_next.push_back(e1);
    eps.push_back(e2);
    const std::string pre = "batch" + std::to_string(k) + "/";
    testing::AddBatch(pre, batches.back(), &in);
    in.push_back({pre + "eps_next", testing::ToRecord(e1, p.batch_size, true)});
    in.push_back({pre + "eps", testing::ToRecord(e2, p.batch_size, true)});
  }
  const testing::Records ref = testing::RunReferenceScript("sac_step_ref.py", "sac" + std::to_string(seed), in);
  for (int k = 0; k < steps; ++k) {
    learner.UpdateOnBatch(batches[k], eps_next[k], eps[k]);
    testing::ExpectStateMatches(learner, ref, "step" + std::to_string(k) + "/");
  }
}

TEST(SacPyTorchReference, DefaultNetworksThreeSteps) {
  LearnerParams p = ReferenceStepParams(16);  // the paper's networks, BatchNorm on, learned temperature
  p.sac.target_entropy = -1.5;
  RunSacReference(p, NetworkShape{}, 3, 42);
}

TEST(SacPyTorchReference, NoBatchNormSmallWidthsFixedTemperature) {
  LearnerParams p;
  p.batch_norm = false;
  const NetworkShape shape = testing::SmallShape();
  p.batch_size = 7;
  p.tau = 0.3;
  p.actor_lr = 3e-3;
  p.critic_lr = 1e-3;
  p.sac.autotune = false;
  p.sac.log_std_min = -3;
  p.sac.log_std_max = 1;
  RunSacReference(p, shape, 3, 7);
}

// The policy file holds the mean heads alone (a deterministic actor acting
// tanh(mean)); exploring samples around it, within bounds, from the rng.
TEST(SacLearner, ExportsTheMeanHeadsAndExploresBySampling) {
  SacLearner learner(LearnerParams{}, NetworkShape{}, 5);
  ReplayBuffer rb = FilledBuffer(500, 500, 6);
  Rng rng(7);
  for (int i = 0; i < 20; ++i) learner.Update(rb, rng);  // non-trivial BN stats
  nn::Policy policy(learner.ActorTensors());
  EXPECT_FALSE(policy.settings().gaussian);
  for (const nn::Tensor& t : learner.ActorTensors()) EXPECT_EQ(t.name.find("log_std"), std::string::npos) << t.name;
  float a1[2], s1[2], s2[2];
  learner.Act(rb.obs().row(3).data(), a1);
  Rng r1(8), r2(8), r3(9);
  learner.ActExploring(rb.obs().row(3).data(), r1, s1);
  learner.ActExploring(rb.obs().row(3).data(), r2, s2);
  EXPECT_EQ(s1[0], s2[0]);  // the same draws give the same sample
  EXPECT_EQ(s1[1], s2[1]);
  double spread = 0;
  for (int k = 0; k < 200; ++k) {
    learner.ActExploring(rb.obs().row(3).data(), r3, s1);
    EXPECT_LE(std::abs(s1[0]), 1.0f);
    EXPECT_LE(std::abs(s1[1]), 1.0f);
    spread += std::abs(s1[0] - a1[0]);
  }
  EXPECT_GT(spread / 200, 1e-3);  // it explores
}

TEST(SacLearner, TheTemperatureMovesOnlyWithAutotune) {
  ReplayBuffer rb = FilledBuffer(500, 500, 6);
  LearnerParams p;
  SacLearner tuned(p, NetworkShape{}, 5);
  p.sac.autotune = false;
  SacLearner fixed(p, NetworkShape{}, 5);
  Rng r1(7), r2(7);
  for (int i = 0; i < 3; ++i) tuned.Update(rb, r1), fixed.Update(rb, r2);
  EXPECT_NE(tuned.alpha(), fixed.alpha());
  EXPECT_NEAR(fixed.alpha(), p.sac.alpha_init, 1e-7);
}

}  // namespace
}  // namespace pf
