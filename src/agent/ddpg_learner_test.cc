// DDPG learner: the full training step against a PyTorch float64 reference
// (tests/pytorch/ddpg_step_ref.py). What every learner promises is tested
// for each in learner_contract_test.cc.
#include "agent/ddpg_learner.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "support/reference_test_support.h"

namespace pf {
namespace {

using testing::AddBatch;
using testing::ExpectStateMatches;
using testing::RandomBatch;
using testing::Record;
using testing::Records;
using testing::ReferenceInput;
using testing::ReferenceStepParams;
using testing::RunReferenceScript;
using testing::SmallShape;
using testing::TorchAvailable;

void RunPyTorchReference(const LearnerParams& p, const NetworkShape& shape, int steps, std::uint64_t seed) {
  if (!TorchAvailable()) GTEST_SKIP() << "/usr/bin/python3 cannot import torch; PyTorch reference test skipped";
  DdpgLearnerT<double> learner(p, shape, seed);
  Rng rng(seed + 1);
  std::vector<std::pair<std::string, Record>> in = ReferenceInput(learner, p, shape, steps, {}, rng);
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

}  // namespace
}  // namespace pf
