// SAC learner: whole update steps against a PyTorch float64 reference
// (tests/pytorch/sac_step_ref.py, the Gaussian noise fed in identically),
// with and without the learned temperature; bit-identical resume; no
// allocation in Update / Act; the exported policy acts tanh(mean); sampled
// exploration stays in bounds and follows the rng.
#include "agent/sac_learner.h"

#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "agent/learner_state.h"
#include "agent/reference_test_support.h"
#include "agent/td3_learner.h"
#include "common/error.h"
#include "nn/alloc_counter.h"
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
  testing::RandomiseNetworks(learner, rng);
  std::vector<std::pair<std::string, Record>> in;
  in.push_back({"config",
                {{15},
                 {p.gamma, p.tau, p.actor_lr, p.critic_lr, p.critic_weight_decay, shape.batch_norm ? 1.0 : 0.0,
                  double(shape.obs_dim), double(shape.actor_hidden), double(shape.actor_head_hidden),
                  double(shape.critic_hidden), double(steps), p.sac.autotune ? 1.0 : 0.0, p.sac.target_entropy,
                  p.sac.log_std_min, p.sac.log_std_max}}});
  testing::AddInitialState(learner, &in);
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
  NetworkShape shape;
  shape.batch_norm = false;
  shape.obs_dim = 9;
  shape.actor_hidden = 12;
  shape.actor_head_hidden = 10;
  shape.critic_hidden = 14;
  p.batch_size = 7;
  p.tau = 0.3;
  p.actor_lr = 3e-3;
  p.critic_lr = 1e-3;
  p.sac.autotune = false;
  p.sac.log_std_min = -3;
  p.sac.log_std_max = 1;
  RunSacReference(p, shape, 3, 7);
}

TEST(SacLearner, UpdateAndActAllocateNothing) {
  SacLearner learner(LearnerParams{}, NetworkShape{}, 8);
  ReplayBuffer rb = FilledBuffer(1000, 1000, 9);
  Rng rng(10);
  float action[2];
  learner.Update(rb, rng);
  learner.Act(rb.obs().row(0).data(), action);
  learner.ActExploring(rb.obs().row(0).data(), rng, action);
  const long long before = testing::HeapAllocations();
  for (int i = 0; i < 5; ++i) {
    learner.Update(rb, rng);
    learner.Act(rb.obs().row(i).data(), action);
    learner.ActExploring(rb.obs().row(i).data(), rng, action);
  }
  EXPECT_EQ(testing::HeapAllocations() - before, 0);
}

TEST(SacLearner, SaveLoadResumesBitIdentically) {
  LearnerParams p;
  p.batch_size = 32;
  ReplayBuffer rb = FilledBuffer(2000, 2000, 11);
  SacLearner a(p, NetworkShape{}, 12);
  Rng rng_a(13);
  for (int i = 0; i < 3; ++i) a.Update(rb, rng_a);
  a.SetLearningRates(5e-5, 7e-4);
  const std::string saved = LearnerStateBytes(a);
  const Rng::State rng_state = rng_a.state();
  for (int i = 0; i < 4; ++i) a.Update(rb, rng_a);

  SacLearner b(p, NetworkShape{}, 999);
  LoadLearnerStateBytes(saved, &b, "saved");
  Rng rng_b(0);
  rng_b.set_state(rng_state);
  for (int i = 0; i < 4; ++i) b.Update(rb, rng_b);
  const auto ta = a.StateTensors(), tb = b.StateTensors();
  ASSERT_EQ(ta.size(), tb.size());
  for (std::size_t i = 0; i < ta.size(); ++i)
    EXPECT_EQ(std::memcmp(ta[i].data, tb[i].data, sizeof(float) * ta[i].size), 0) << ta[i].name;
  EXPECT_EQ(a.alpha(), b.alpha());
  EXPECT_NE(a.alpha(), 0.2);  // the temperature moved

  EXPECT_THROW(LoadLearnerStateBytes("junk", &b, "saved"), Error);
  Td3Learner td3(p, NetworkShape{}, 1);  // another algorithm's state
  try {
    LoadLearnerStateBytes(LearnerStateBytes(td3), &b, "td3 state");
    ADD_FAILURE() << "SAC loaded a TD3 state";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is missing"), std::string::npos) << e.what();
  }
}

TEST(SacLearner, ExportedPolicyActsTanhOfTheMeanAndSamplesStayInBounds) {
  SacLearner learner(LearnerParams{}, NetworkShape{}, 5);
  ReplayBuffer rb = FilledBuffer(500, 500, 6);
  Rng rng(7);
  for (int i = 0; i < 20; ++i) learner.Update(rb, rng);  // non-trivial BN stats
  nn::Policy policy(learner.ActorTensors());
  EXPECT_FALSE(policy.settings().gaussian);
  float a1[2], a2[2], s1[2], s2[2];
  learner.Act(rb.obs().row(3).data(), a1);
  policy.Act(rb.obs().row(3).data(), a2);
  EXPECT_EQ(a1[0], a2[0]);
  EXPECT_EQ(a1[1], a2[1]);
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

}  // namespace
}  // namespace pf
