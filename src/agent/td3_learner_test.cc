// TD3 learner: whole update steps against a PyTorch float64 reference
// (tests/pytorch/td3_step_ref.py), including the delayed actor / target
// steps and the clipped smoothing noise; bit-identical resume; no
// allocation in Update / Act.
#include "agent/td3_learner.h"

#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "agent/learner_state.h"
#include "agent/reference_test_support.h"
#include "common/error.h"
#include "nn/alloc_counter.h"

namespace pf {
namespace {

using testing::FilledBuffer;
using testing::Record;
using testing::ReferenceStepParams;

void RunTd3Reference(const LearnerParams& p, const NetworkShape& shape, int steps, std::uint64_t seed) {
  if (!testing::TorchAvailable()) GTEST_SKIP() << "/usr/bin/python3 cannot import torch; PyTorch reference skipped";
  Td3LearnerT<double> learner(p, shape, seed);
  Rng rng(seed + 1);
  testing::RandomiseNetworks(learner, rng);
  std::vector<std::pair<std::string, Record>> in;
  in.push_back({"config",
                {{14},
                 {p.gamma, p.tau, p.actor_lr, p.critic_lr, p.critic_weight_decay, shape.batch_norm ? 1.0 : 0.0,
                  double(shape.obs_dim), double(shape.actor_hidden), double(shape.actor_head_hidden),
                  double(shape.critic_hidden), double(steps), p.td3.policy_noise, p.td3.noise_clip,
                  double(p.td3.policy_delay)}}});
  testing::AddInitialState(learner, &in);
  std::vector<ReplayBatchT<double>> batches;
  std::vector<nn::Mat<double>> noise;
  for (int k = 0; k < steps; ++k) {
    batches.push_back(testing::RandomBatch(rng, shape.obs_dim, p.batch_size));
    // Wide enough that the clip at noise_clip and at the action bounds both act.
    nn::Mat<double> z(2, p.batch_size);
    for (int j = 0; j < p.batch_size; ++j) z(0, j) = 2.5 * rng.Normal(), z(1, j) = 2.5 * rng.Normal();
    noise.push_back(z);
    const std::string pre = "batch" + std::to_string(k) + "/";
    testing::AddBatch(pre, batches.back(), &in);
    in.push_back({pre + "z", testing::ToRecord(z, p.batch_size, true)});
  }
  const testing::Records ref = testing::RunReferenceScript("td3_step_ref.py", "td3" + std::to_string(seed), in);
  for (int k = 0; k < steps; ++k) {
    learner.UpdateOnBatch(batches[k], noise[k]);
    testing::ExpectStateMatches(learner, ref, "step" + std::to_string(k) + "/");
  }
}

TEST(Td3PyTorchReference, DefaultNetworksFourStepsTwoActorSteps) {
  LearnerParams p = ReferenceStepParams(16);  // the paper's networks, BatchNorm on
  p.td3.policy_noise = 0.3;
  RunTd3Reference(p, NetworkShape{}, 4, 42);
}

TEST(Td3PyTorchReference, NoBatchNormSmallWidthsDelayThree) {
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
  p.td3.policy_delay = 3;
  p.td3.noise_clip = 0.3;
  RunTd3Reference(p, shape, 4, 7);
}

TEST(Td3Learner, UpdateAndActAllocateNothing) {
  Td3Learner learner(LearnerParams{}, NetworkShape{}, 8);
  ReplayBuffer rb = FilledBuffer(1000, 1000, 9);
  Rng rng(10);
  float action[2];
  learner.Update(rb, rng);
  learner.Update(rb, rng);  // warm-up, an actor step included
  learner.Act(rb.obs().row(0).data(), action);
  const long long before = testing::HeapAllocations();
  for (int i = 0; i < 5; ++i) {
    learner.Update(rb, rng);
    learner.Act(rb.obs().row(i).data(), action);
  }
  EXPECT_EQ(testing::HeapAllocations() - before, 0);
}

TEST(Td3Learner, SaveLoadResumesBitIdentically) {
  LearnerParams p;
  p.batch_size = 32;
  ReplayBuffer rb = FilledBuffer(2000, 2000, 11);
  Td3Learner a(p, NetworkShape{}, 12);
  Rng rng_a(13);
  for (int i = 0; i < 3; ++i) a.Update(rb, rng_a);  // odd: the next update steps the actor
  a.SetLearningRates(5e-5, 7e-4);
  const std::string saved = LearnerStateBytes(a);
  const Rng::State rng_state = rng_a.state();
  for (int i = 0; i < 4; ++i) a.Update(rb, rng_a);

  Td3Learner b(p, NetworkShape{}, 999);
  LoadLearnerStateBytes(saved, &b, "saved");
  Rng rng_b(0);
  rng_b.set_state(rng_state);
  for (int i = 0; i < 4; ++i) b.Update(rb, rng_b);
  const auto ta = a.StateTensors(), tb = b.StateTensors();
  ASSERT_EQ(ta.size(), tb.size());
  for (std::size_t i = 0; i < ta.size(); ++i)
    EXPECT_EQ(std::memcmp(ta[i].data, tb[i].data, sizeof(float) * ta[i].size), 0) << ta[i].name;
  EXPECT_EQ(a.stats().actor_loss, b.stats().actor_loss);
  EXPECT_EQ(b.updates(), 7);

  NetworkShape other;
  other.critic_hidden = 64;
  Td3Learner c(p, other, 1);
  EXPECT_THROW(LoadLearnerStateBytes(saved, &c, "saved"), Error);
  EXPECT_THROW(LoadLearnerStateBytes("junk", &b, "saved"), Error);
  EXPECT_THROW(LoadLearnerStateBytes(saved.substr(0, saved.size() - 1), &b, "saved"), Error);
}

TEST(Td3Learner, ActorAndTargetsStepOnlyEveryPolicyDelayUpdates) {
  LearnerParams p;
  p.td3.policy_delay = 3;
  Td3Learner learner(p, NetworkShape{}, 14);
  ReplayBuffer rb = FilledBuffer(500, 500, 15);
  Rng rng(16);
  std::vector<float> actor_before(learner.StateTensors()[0].data, learner.StateTensors()[0].data + 10);
  learner.Update(rb, rng);
  learner.Update(rb, rng);
  EXPECT_EQ(std::memcmp(actor_before.data(), learner.StateTensors()[0].data, sizeof(float) * 10), 0);
  EXPECT_EQ(learner.stats().actor_loss, 0.0);
  learner.Update(rb, rng);
  EXPECT_NE(std::memcmp(actor_before.data(), learner.StateTensors()[0].data, sizeof(float) * 10), 0);
  EXPECT_NE(learner.stats().actor_loss, 0.0);
}

}  // namespace
}  // namespace pf
