// Benchmark workloads of the learner:
//   BM_DdpgStep (P64): one DDPG training step (critic update, actor update,
//     both Polyak updates), default networks with BatchNorm, batch 64, from a
//     full 100,000-transition replay buffer; one thread.
//   BM_Td3Step, BM_SacStep: one TD3 / SAC training step on the same
//     workload (the paper's networks for actor and both critics, batch 64,
//     one thread); TD3's includes the delayed actor step every other call.
//   BM_PolicyAct (ACT): one actor forward pass for one observation, running
//     BatchNorm statistics; one thread.
// The buffer holds random transitions; the learner is first trained for a
// few steps so that BatchNorm statistics and Adam moments are not trivial.
#include <benchmark/benchmark.h>

#include <vector>

#include "agent/ddpg_learner.h"
#include "agent/sac_learner.h"
#include "agent/td3_learner.h"
#include "agent/replay_buffer.h"
#include "common/rng.h"

namespace {

const pf::ReplayBuffer& FullBuffer() {
  static const pf::ReplayBuffer* buffer = [] {
    auto* rb = new pf::ReplayBuffer(pf::ReplayBuffer::kDefaultCapacity, 77, 2);
    pf::Rng rng(1);
    std::vector<float> obs(77), next(77);
    while (!rb->full()) {
      for (int i = 0; i < 77; ++i) obs[i] = float(rng.Uniform(-2, 2)), next[i] = float(rng.Uniform(-2, 2));
      const float act[2] = {float(rng.Uniform(-1, 1)), float(rng.Uniform(-1, 1))};
      rb->Add(obs.data(), act, float(rng.Uniform(-1, 1.5)), next.data(), rng.Uniform01() < 0.02);
    }
    return rb;
  }();
  return *buffer;
}

template <typename L>
void LearnerStep(benchmark::State& state) {
  const pf::ReplayBuffer& rb = FullBuffer();
  L learner(pf::LearnerParams{}, pf::NetworkShape{}, 2);
  pf::Rng rng(3);
  for (int i = 0; i < 20; ++i) learner.Update(rb, rng);
  for (auto _ : state) {
    learner.Update(rb, rng);
    benchmark::DoNotOptimize(learner.stats().critic_loss);
  }
  state.counters["batch"] = pf::LearnerParams{}.batch_size;
}
void BM_DdpgStep(benchmark::State& state) { LearnerStep<pf::DdpgLearner>(state); }
void BM_Td3Step(benchmark::State& state) { LearnerStep<pf::Td3Learner>(state); }
void BM_SacStep(benchmark::State& state) { LearnerStep<pf::SacLearner>(state); }
BENCHMARK(BM_DdpgStep)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_Td3Step)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_SacStep)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_PolicyAct(benchmark::State& state) {
  const pf::ReplayBuffer& rb = FullBuffer();
  pf::DdpgLearner learner(pf::LearnerParams{}, pf::NetworkShape{}, 4);
  pf::Rng rng(5);
  for (int i = 0; i < 20; ++i) learner.Update(rb, rng);
  float action[2];
  std::size_t k = 0;
  for (auto _ : state) {
    learner.Act(rb.obs().row(static_cast<Eigen::Index>(k)).data(), action);
    benchmark::DoNotOptimize(action);
    k = (k + 1) & 1023;
  }
}
BENCHMARK(BM_PolicyAct)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

}  // namespace
