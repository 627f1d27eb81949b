// TD3 learner: whole update steps against a PyTorch float64 reference
// (tests/pytorch/td3_step_ref.py), including the delayed actor / target
// steps and the clipped smoothing noise; the delay itself. What every
// learner promises is tested for each in learner_contract_test.cc.
#include "agent/td3_learner.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "support/reference_test_support.h"

namespace pf {
namespace {

using testing::FilledBuffer;
using testing::Record;
using testing::ReferenceStepParams;

void RunTd3Reference(const LearnerParams& p, const NetworkShape& shape, int steps, std::uint64_t seed) {
  if (!testing::TorchAvailable()) GTEST_SKIP() << "/usr/bin/python3 cannot import torch; PyTorch reference skipped";
  Td3LearnerT<double> learner(p, shape, seed);
  Rng rng(seed + 1);
  std::vector<std::pair<std::string, Record>> in = testing::ReferenceInput(
      learner, p, shape, steps, {p.td3.policy_noise, p.td3.noise_clip, double(p.td3.policy_delay)}, rng);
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
  const NetworkShape shape = testing::SmallShape();
  p.batch_size = 7;
  p.tau = 0.3;
  p.actor_lr = 3e-3;
  p.critic_lr = 1e-3;
  p.td3.policy_delay = 3;
  p.td3.noise_clip = 0.3;
  RunTd3Reference(p, shape, 4, 7);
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
