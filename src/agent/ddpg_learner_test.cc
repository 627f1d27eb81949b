// DDPG learner: the full training step against a PyTorch float64 reference
// (tests/pytorch/ddpg_step_ref.py), bit-identical resume, no allocation in
// Update / Act, parameter validation, and an end-to-end learning check.
#include "agent/ddpg_learner.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "agent/learner_state.h"
#include "agent/reference_test_support.h"
#include "common/error.h"
#include "nn/alloc_counter.h"
#include "nn/policy.h"

namespace pf {
namespace {

using testing::AddBatch;
using testing::FilledBuffer;
using testing::ReferenceStepParams;
using testing::AddInitialState;
using testing::ExpectStateMatches;
using testing::RandomBatch;
using testing::RandomiseNetworks;
using testing::Record;
using testing::Records;
using testing::RunReferenceScript;
using testing::TorchAvailable;

// Every width different, so that a transposed weight cannot pass.
NetworkShape SmallShape() {
  NetworkShape s;
  s.batch_norm = false;
  s.obs_dim = 9;
  s.actor_hidden = 12;
  s.actor_head_hidden = 10;
  s.critic_hidden = 14;
  return s;
}


void RunPyTorchReference(const LearnerParams& p, const NetworkShape& shape, int steps, std::uint64_t seed) {
  if (!TorchAvailable()) GTEST_SKIP() << "/usr/bin/python3 cannot import torch; PyTorch reference test skipped";
  DdpgLearnerT<double> learner(p, shape, seed);
  Rng rng(seed + 1);
  RandomiseNetworks(learner, rng);

  std::vector<std::pair<std::string, Record>> in;
  in.push_back({"config",
                {{11},
                 {p.gamma, p.tau, p.actor_lr, p.critic_lr, p.critic_weight_decay, shape.batch_norm ? 1.0 : 0.0,
                  double(shape.obs_dim), double(shape.actor_hidden), double(shape.actor_head_hidden),
                  double(shape.critic_hidden), double(steps)}}});
  AddInitialState(learner, &in);
  std::vector<ReplayBatchT<double>> batches;
  for (int k = 0; k < steps; ++k) {
    batches.push_back(RandomBatch(rng, shape.obs_dim, p.batch_size));
    AddBatch("batch" + std::to_string(k) + "/", batches.back(), &in);
  }
  const Records ref = RunReferenceScript("ddpg_step_ref.py", "ddpg" + std::to_string(seed), in);
  for (int k = 0; k < steps; ++k) {
    learner.UpdateOnBatch(batches[k]);
    ExpectStateMatches(learner, ref, "step" + std::to_string(k) + "/");
  }
}

TEST(DdpgPyTorchReference, DefaultNetworksThreeSteps) {
  LearnerParams p = ReferenceStepParams(16);  // the paper's networks, BatchNorm on
  RunPyTorchReference(p, NetworkShape{}, 3, 42);
}

TEST(DdpgPyTorchReference, NoBatchNormSmallWidths) {
  LearnerParams p;
  p.batch_norm = false;
  NetworkShape shape = SmallShape();
  p.batch_size = 7;
  p.tau = 0.3;
  p.actor_lr = 3e-3;
  p.critic_lr = 1e-3;
  RunPyTorchReference(p, shape, 3, 7);
}

// ---- other learner tests

TEST(DdpgLearner, ValidationNamesTheField) {
  LearnerParams p;
  EXPECT_EQ(p.Validate(), "");
  NetworkShape shape;
  shape.actor_hidden = 0;
  EXPECT_EQ(shape.Validate().rfind("network.actor_hidden", 0), 0u) << shape.Validate();
  EXPECT_THROW(DdpgLearner(p, shape, 1), Error);
  p.tau = 0;
  EXPECT_EQ(p.Validate(), "ddpg.tau = 0: must be in (0, 1]");
  EXPECT_THROW(DdpgLearner(p, NetworkShape{}, 1), Error);
  p = LearnerParams{};
  p.batch_size = 1;  // BatchNorm needs two samples
  EXPECT_EQ(p.Validate().rfind("ddpg.batch_size", 0), 0u);
  p.batch_norm = false;
  EXPECT_EQ(p.Validate(), "");
  p.gamma = 1.5;
  EXPECT_EQ(p.Validate(), "ddpg.gamma = 1.5: must be in [0, 1]");
  p = LearnerParams{};
  p.algorithm = "ppo";
  EXPECT_EQ(p.Validate().rfind("agent.algorithm = \"ppo\": must be one of \"ddpg\"", 0), 0u) << p.Validate();
}

TEST(DdpgLearner, TargetsStartAsCopies) {
  DdpgLearner learner(LearnerParams{}, NetworkShape{}, 3);
  const auto& a = learner.actor();
  const auto& at = learner.actor_target();
  EXPECT_EQ(std::memcmp(a.params(), at.params(), sizeof(float) * a.params_size()), 0);
  const auto& c = learner.critic();
  const auto& ct = learner.critic_target();
  EXPECT_EQ(std::memcmp(c.params(), ct.params(), sizeof(float) * c.params_size()), 0);
  DdpgLearner other(LearnerParams{}, NetworkShape{}, 4);
  EXPECT_NE(std::memcmp(a.params(), other.actor().params(), sizeof(float) * a.params_size()), 0);
}

TEST(DdpgLearner, ActMatchesPolicyFromExportedTensors) {
  DdpgLearner learner(LearnerParams{}, NetworkShape{}, 5);
  ReplayBuffer rb = FilledBuffer(500, 500, 6);
  Rng rng(7);
  for (int i = 0; i < 20; ++i) learner.Update(rb, rng);  // non-trivial BN stats
  nn::Policy policy(learner.ActorTensors());
  float a1[2], a2[2];
  learner.Act(rb.obs().row(3).data(), a1);
  policy.Act(rb.obs().row(3).data(), a2);
  EXPECT_EQ(a1[0], a2[0]);
  EXPECT_EQ(a1[1], a2[1]);
  EXPECT_LE(std::abs(a1[0]), 1.0f);
}

TEST(DdpgLearner, UpdateAndActAllocateNothing) {
  DdpgLearner learner(LearnerParams{}, NetworkShape{}, 8);
  ReplayBuffer rb = FilledBuffer(1000, 1000, 9);
  Rng rng(10);
  float action[2];
  learner.Update(rb, rng);  // warm-up (e.g. Eigen's one-time cache-size query)
  learner.Act(rb.obs().row(0).data(), action);
  const long long before = testing::HeapAllocations();
  for (int i = 0; i < 5; ++i) {
    learner.Update(rb, rng);
    learner.Act(rb.obs().row(i).data(), action);
  }
  EXPECT_EQ(testing::HeapAllocations() - before, 0);
  // (Only the float learner is promised allocation-free: in double, Eigen's
  // GEMM packing buffer for the stacked 256-row head layer exceeds its
  // 128 KB stack limit and is taken from the heap.)
}

TEST(DdpgLearner, SaveLoadResumesBitIdentically) {
  LearnerParams p;
  p.batch_size = 32;
  ReplayBuffer rb = FilledBuffer(2000, 2000, 11);
  DdpgLearner a(p, NetworkShape{}, 12);
  Rng rng_a(13);
  for (int i = 0; i < 3; ++i) a.Update(rb, rng_a);
  a.SetLearningRates(5e-5, 7e-4);
  const std::string saved = LearnerStateBytes(a);
  const Rng::State rng_state = rng_a.state();
  for (int i = 0; i < 4; ++i) a.Update(rb, rng_a);

  DdpgLearner b(p, NetworkShape{}, 999);  // different init, all overwritten by Load
  LoadLearnerStateBytes(saved, &b, "saved");
  Rng rng_b(0);
  rng_b.set_state(rng_state);
  for (int i = 0; i < 4; ++i) b.Update(rb, rng_b);
  const auto ta = a.StateTensors(), tb = b.StateTensors();
  ASSERT_EQ(ta.size(), tb.size());
  for (std::size_t i = 0; i < ta.size(); ++i)
    EXPECT_EQ(std::memcmp(ta[i].data, tb[i].data, sizeof(float) * ta[i].size), 0) << ta[i].name;
  EXPECT_EQ(a.stats().critic_loss, b.stats().critic_loss);
  EXPECT_EQ(a.actor_adam().step_count(), 7);
  EXPECT_EQ(b.actor_adam().step_count(), 7);
  EXPECT_EQ(b.critic_adam().params().lr, 7e-4);

  NetworkShape other;
  other.critic_hidden = 64;
  DdpgLearner c(p, other, 1);
  EXPECT_THROW(LoadLearnerStateBytes(saved, &c, "saved"), Error);
  EXPECT_THROW(LoadLearnerStateBytes("junk", &b, "saved"), Error);
}

// End to end: a contextual bandit (gamma = 0). The observation carries one
// number c in [-1, 1] (the rest is 0) and the reward -(a0 - 0.5 c)^2 -
// (a1 + 0.3)^2 peaks at a = (0.5 c, -0.3): the critic must fit it and the
// actor must learn the state-dependent best action.
TEST(DdpgLearner, LearnsTheBestActionOfABandit) {
  LearnerParams p;
  p.gamma = 0.0;
  p.actor_lr = 3e-4;
  p.critic_lr = 1e-3;
  DdpgLearner learner(p, NetworkShape{}, 21);
  ReplayBuffer rb(5000, 77, 2);
  Rng rng(22);
  std::vector<float> obs(77, 0.0f);
  for (int k = 0; k < 5000; ++k) {
    obs[0] = float(rng.Uniform(-1, 1));
    const float a[2] = {float(rng.Uniform(-1, 1)), float(rng.Uniform(-1, 1))};
    const float r = -(a[0] - 0.5f * obs[0]) * (a[0] - 0.5f * obs[0]) - (a[1] + 0.3f) * (a[1] + 0.3f);
    rb.Add(obs.data(), a, r, obs.data(), false);
  }
  double first_loss = 0;
  auto mean_error = [&] {
    double err = 0;
    float action[2];
    for (int k = 0; k <= 20; ++k) {
      obs[0] = -1.0f + 0.1f * k;
      learner.Act(obs.data(), action);
      err += std::abs(action[0] - 0.5 * obs[0]) + std::abs(action[1] + 0.3);
    }
    return err / 42;
  };
  const double initial_error = mean_error();
  for (int i = 0; i < 1000; ++i) {
    learner.Update(rb, rng);
    if (i == 0) first_loss = learner.stats().critic_loss;
    if (i % 250 == 0 && std::getenv("PF_VERBOSE"))
      std::cout << i << " critic loss " << learner.stats().critic_loss << " error " << mean_error() << "\n";
  }
  EXPECT_LT(learner.stats().critic_loss, 0.1 * first_loss);
  EXPECT_GT(initial_error, 0.2);
  EXPECT_LT(mean_error(), 0.08);
}

}  // namespace
}  // namespace pf
