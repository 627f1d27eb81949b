// What the machine charges for handing data from one core to the other
// (docs/algorithms.md, "Two cores"):
//   BM_HandOffChain/<dependent>/<threads>: a chain of 10 dense layers
//     (128 x 128 weights, a batch of 64, the paper's network sizes), each
//     layer's output rows cut in two and computed as one nn::TwoParts task,
//     on one thread (nn::InOrderParts) or two (WorkerTeam). With
//     dependent = 1 each layer reads the previous layer's output, half of
//     which the other core has just written (what any split of a network
//     does between its stages); with 0 every layer reads the same input, so
//     nothing moves between the cores. The time is per layer (per task).
// Their ratios bound what train.threads = 2 can gain here: the independent
// pair is the hand-off's cost, the dependent pair adds the cost of moving
// half an activation matrix (16 kB) between the cores.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>

#include "common/worker_team.h"
#include "nn/parallel.h"

namespace {

void BM_HandOffChain(benchmark::State& state) {
  const bool dependent = state.range(0) != 0;
  const bool two_threads = state.range(1) == 2;
  constexpr int kWidth = 128, kBatch = 64, kLayers = 10;
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<RowMajor> w(kLayers);
  std::vector<Eigen::MatrixXf> x(kLayers + 1);
  for (auto& m : w) m = RowMajor::Random(kWidth, kWidth) * 0.1f;
  for (auto& m : x) m = Eigen::MatrixXf::Random(kWidth, kBatch);
  pf::nn::InOrderParts in_order;
  pf::WorkerTeam team;
  pf::nn::TwoParts& parts = two_threads ? static_cast<pf::nn::TwoParts&>(team) : in_order;
  for (auto _ : state) {
    for (int l = 0; l < kLayers; ++l) {
      const Eigen::MatrixXf& in = dependent ? x[l] : x[0];
      Eigen::MatrixXf& out = x[l + 1];
      parts.Run([&](int part) {
        const pf::nn::PartRange r = pf::nn::SplitRange(kWidth, part);
        out.middleRows(r.begin, r.size()).noalias() = w[l].middleRows(r.begin, r.size()) * in;
      });
    }
    benchmark::DoNotOptimize(x[kLayers].data());
  }
  state.SetItemsProcessed(state.iterations() * kLayers);  // items = tasks
}
// Wall time: the CPU time counts the calling thread only.
BENCHMARK(BM_HandOffChain)
    ->ArgNames({"dependent", "threads"})
    ->ArgsProduct({{0, 1}, {1, 2}})
    ->Unit(benchmark::kMicrosecond)
    ->MinTime(1.0)
    ->UseRealTime();

}  // namespace
