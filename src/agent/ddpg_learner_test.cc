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

#include "common/error.h"
#include "nn/alloc_counter.h"
#include "nn/policy.h"

namespace pf {
namespace {

// ---- tensor files shared with the Python reference (see tests/pytorch/tensor_io.py)

struct Record {
  std::vector<std::int64_t> shape;
  std::vector<double> data;
};
using Records = std::map<std::string, Record>;

void WriteRecords(const std::string& path, const std::vector<std::pair<std::string, Record>>& recs) {
  std::ofstream f(path, std::ios::binary);
  for (const auto& [name, r] : recs) {
    const std::uint32_t len = static_cast<std::uint32_t>(name.size()), ndim = static_cast<std::uint32_t>(r.shape.size());
    f.write(reinterpret_cast<const char*>(&len), 4);
    f.write(name.data(), len);
    f.write(reinterpret_cast<const char*>(&ndim), 4);
    f.write(reinterpret_cast<const char*>(r.shape.data()), 8 * ndim);
    f.write(reinterpret_cast<const char*>(r.data.data()), static_cast<std::streamsize>(8 * r.data.size()));
  }
  ASSERT_TRUE(f.good()) << path;
}

Records ReadRecords(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  Records out;
  std::uint32_t len = 0;
  while (f.read(reinterpret_cast<char*>(&len), 4)) {
    std::string name(len, '\0');
    f.read(name.data(), len);
    std::uint32_t ndim = 0;
    f.read(reinterpret_cast<char*>(&ndim), 4);
    Record r;
    r.shape.resize(ndim);
    f.read(reinterpret_cast<char*>(r.shape.data()), 8 * ndim);
    std::size_t count = 1;
    for (auto d : r.shape) count *= static_cast<std::size_t>(d);
    r.data.resize(count);
    f.read(reinterpret_cast<char*>(r.data.data()), static_cast<std::streamsize>(8 * count));
    out[name] = std::move(r);
  }
  return out;
}

bool TorchAvailable() { return std::system("/usr/bin/python3 -c 'import torch' > /dev/null 2>&1") == 0; }

// Random but well-scaled values for every network tensor, so that no
// gradient is negligible (the default last-layer init of 1e-6 would hide
// most of the step) and the targets differ from the online networks.
void RandomiseNetworks(DdpgLearnerT<double>& learner, Rng& rng) {
  for (auto& t : learner.StateTensors()) {
    if (t.name.find("_adam/") != std::string::npos) continue;
    const bool is_bn = t.name.find("bn") != std::string::npos;
    const std::string leaf = t.name.substr(t.name.rfind('.') + 1);
    double lo = -0.3, hi = 0.3;
    if (leaf == "running_var" || (is_bn && leaf == "weight")) lo = 0.5, hi = 1.5;
    if (!is_bn && leaf == "weight") hi = 1.5 / std::sqrt(static_cast<double>(t.shape[1])), lo = -hi;
    for (std::size_t i = 0; i < t.size; ++i) t.data[i] = rng.Uniform(lo, hi);
  }
}

ReplayBatchT<double> RandomBatch(Rng& rng, int obs_dim, int n) {
  ReplayBatchT<double> b(obs_dim, 2, n);
  b.size = n;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < obs_dim; ++i) b.obs(i, j) = rng.Uniform(-2, 2), b.next_obs(i, j) = rng.Uniform(-2, 2);
    b.action(0, j) = rng.Uniform(-1, 1), b.action(1, j) = rng.Uniform(-1, 1);
    b.reward(0, j) = rng.Uniform(-1, 1.5);
    b.done(0, j) = rng.Uniform01() < 0.25 ? 1.0 : 0.0;
  }
  return b;
}

Record ToRecord(const nn::Mat<double>& m, int n, bool per_sample_row) {
  // Our batches are [features, n] column-major, i.e. [n, features] row-major.
  Record r;
  r.shape = {n, per_sample_row ? static_cast<std::int64_t>(m.rows()) : 1};
  r.data.assign(m.data(), m.data() + m.rows() * n);
  return r;
}

void RunPyTorchReference(const DdpgLearnerParams& p, int steps, std::uint64_t seed) {
  if (!TorchAvailable()) GTEST_SKIP() << "/usr/bin/python3 cannot import torch; PyTorch reference test skipped";
  DdpgLearnerT<double> learner(p, seed);
  Rng rng(seed + 1);
  RandomiseNetworks(learner, rng);

  std::vector<std::pair<std::string, Record>> in;
  in.push_back({"config",
                {{11},
                 {p.gamma, p.tau, p.actor_lr, p.critic_lr, p.critic_weight_decay, p.batch_norm ? 1.0 : 0.0,
                  double(p.obs_dim), double(p.actor_hidden), double(p.actor_head_hidden), double(p.critic_hidden),
                  double(steps)}}});
  for (const auto& t : learner.StateTensors()) {
    if (t.name.find("_adam/") != std::string::npos) continue;
    in.push_back({"init/" + t.name, {t.shape, std::vector<double>(t.data, t.data + t.size)}});
  }
  std::vector<ReplayBatchT<double>> batches;
  for (int k = 0; k < steps; ++k) {
    batches.push_back(RandomBatch(rng, p.obs_dim, p.batch_size));
    const auto& b = batches.back();
    const std::string pre = "batch" + std::to_string(k) + "/";
    in.push_back({pre + "obs", ToRecord(b.obs, b.size, true)});
    in.push_back({pre + "action", ToRecord(b.action, b.size, true)});
    in.push_back({pre + "reward", ToRecord(b.reward, b.size, false)});
    in.push_back({pre + "next_obs", ToRecord(b.next_obs, b.size, true)});
    in.push_back({pre + "done", ToRecord(b.done, b.size, false)});
  }
  const std::string base = ::testing::TempDir() + "pf_ddpg_ref_" + std::to_string(::getpid()) + "_" +
                           std::to_string(seed);
  WriteRecords(base + ".in", in);
  const std::string cmd = std::string("/usr/bin/python3 ") + PATHFOLLOW_SOURCE_DIR +
                          "/tests/pytorch/ddpg_step_ref.py " + base + ".in " + base + ".out";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const Records ref = ReadRecords(base + ".out");
  if (!std::getenv("PF_KEEP_REFERENCE_FILES")) {  // set it to inspect them
    std::remove((base + ".in").c_str());
    std::remove((base + ".out").c_str());
  }

  for (int k = 0; k < steps; ++k) {
    learner.UpdateOnBatch(batches[k]);
    const std::string pre = "step" + std::to_string(k) + "/";
    int compared = 0;
    double worst = 0;
    std::string worst_name;
    for (const auto& t : learner.StateTensors()) {
      auto it = ref.find(pre + t.name);
      ASSERT_NE(it, ref.end()) << "reference lacks " << pre + t.name;
      ASSERT_EQ(it->second.shape, t.shape) << t.name;
      double max_ref = 0, max_diff = 0;
      for (std::size_t i = 0; i < t.size; ++i) {
        max_ref = std::max(max_ref, std::abs(it->second.data[i]));
        max_diff = std::max(max_diff, std::abs(it->second.data[i] - t.data[i]));
      }
      const double rel = max_diff / std::max(max_ref, 1e-300);
      if (rel > worst) worst = rel, worst_name = t.name;
      EXPECT_LE(rel, 1e-10) << pre << t.name << ": max |diff| " << max_diff << " (max |ref| " << max_ref << ")";
      ++compared;
    }
    // Every reference tensor was compared (3 scalars are the stats).
    EXPECT_EQ(compared + 3, static_cast<int>(std::count_if(ref.begin(), ref.end(), [&](const auto& r) {
                return r.first.rfind(pre, 0) == 0;
              })));
    auto stat = [&](const char* name) { return ref.at(pre + name).data[0]; };
    EXPECT_NEAR(learner.stats().critic_loss, stat("critic_loss"), 1e-10 * std::abs(stat("critic_loss")));
    EXPECT_NEAR(learner.stats().actor_loss, stat("actor_loss"), 1e-10 * std::max(1.0, std::abs(stat("actor_loss"))));
    EXPECT_NEAR(learner.stats().mean_q, stat("mean_q"), 1e-10 * std::max(1.0, std::abs(stat("mean_q"))));
    std::cout << "step " << k << ": " << compared << " tensors match PyTorch, worst relative difference "
              << worst << " (" << worst_name << ")\n";
  }
}

TEST(DdpgPyTorchReference, DefaultNetworksThreeSteps) {
  DdpgLearnerParams p;  // the paper's networks, BatchNorm on
  p.batch_size = 16;
  p.gamma = 0.9;
  p.tau = 0.1;  // large, so a wrong Polyak shows
  p.actor_lr = 1e-3;
  p.critic_lr = 2e-3;
  p.critic_weight_decay = 0.01;
  RunPyTorchReference(p, 3, 42);
}

TEST(DdpgPyTorchReference, NoBatchNormSmallWidths) {
  DdpgLearnerParams p;
  p.batch_norm = false;
  p.obs_dim = 9;
  p.actor_hidden = 12;
  p.actor_head_hidden = 10;
  p.critic_hidden = 14;
  p.batch_size = 7;
  p.tau = 0.3;
  p.actor_lr = 3e-3;
  RunPyTorchReference(p, 3, 7);
}

// ---- other learner tests

ReplayBuffer FilledBuffer(std::size_t capacity, std::size_t count, std::uint64_t seed) {
  ReplayBuffer rb(capacity, 77, 2);
  Rng rng(seed);
  std::vector<float> obs(77), next(77);
  for (std::size_t k = 0; k < count; ++k) {
    for (int i = 0; i < 77; ++i) obs[i] = float(rng.Uniform(-1, 1)), next[i] = float(rng.Uniform(-1, 1));
    const float act[2] = {float(rng.Uniform(-1, 1)), float(rng.Uniform(-1, 1))};
    rb.Add(obs.data(), act, float(rng.Uniform(-1, 1)), next.data(), rng.Uniform01() < 0.1);
  }
  return rb;
}

TEST(DdpgLearner, ValidationNamesTheField) {
  DdpgLearnerParams p;
  EXPECT_EQ(p.Validate(), "");
  p.actor_hidden = 0;
  EXPECT_EQ(p.Validate().rfind("ddpg.actor_hidden", 0), 0u) << p.Validate();
  EXPECT_THROW(DdpgLearner(p, 1), Error);
  p = DdpgLearnerParams{};
  p.tau = 0;
  EXPECT_EQ(p.Validate().rfind("ddpg.tau", 0), 0u);
  p = DdpgLearnerParams{};
  p.batch_size = 1;  // BatchNorm needs two samples
  EXPECT_EQ(p.Validate().rfind("ddpg.batch_size", 0), 0u);
  p.batch_norm = false;
  EXPECT_EQ(p.Validate(), "");
  p.gamma = 1.5;
  EXPECT_EQ(p.Validate().rfind("ddpg.gamma", 0), 0u);
}

TEST(DdpgLearner, TargetsStartAsCopies) {
  DdpgLearner learner(DdpgLearnerParams{}, 3);
  const auto& a = learner.actor();
  const auto& at = learner.actor_target();
  EXPECT_EQ(std::memcmp(a.params(), at.params(), sizeof(float) * a.params_size()), 0);
  const auto& c = learner.critic();
  const auto& ct = learner.critic_target();
  EXPECT_EQ(std::memcmp(c.params(), ct.params(), sizeof(float) * c.params_size()), 0);
  DdpgLearner other(DdpgLearnerParams{}, 4);
  EXPECT_NE(std::memcmp(a.params(), other.actor().params(), sizeof(float) * a.params_size()), 0);
}

TEST(DdpgLearner, ActMatchesPolicyFromExportedTensors) {
  DdpgLearner learner(DdpgLearnerParams{}, 5);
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
  DdpgLearner learner(DdpgLearnerParams{}, 8);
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
  DdpgLearnerParams p;
  p.batch_size = 32;
  ReplayBuffer rb = FilledBuffer(2000, 2000, 11);
  DdpgLearner a(p, 12);
  Rng rng_a(13);
  for (int i = 0; i < 3; ++i) a.Update(rb, rng_a);
  a.SetLearningRates(5e-5, 7e-4);
  std::stringstream saved;
  a.Save(saved);
  const Rng::State rng_state = rng_a.state();
  for (int i = 0; i < 4; ++i) a.Update(rb, rng_a);

  DdpgLearner b(p, 999);  // different init, all overwritten by Load
  b.Load(saved);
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

  DdpgLearnerParams other = p;
  other.critic_hidden = 64;
  DdpgLearner c(other, 1);
  saved.clear();
  saved.seekg(0);
  EXPECT_THROW(c.Load(saved), Error);
  std::stringstream junk("junk");
  EXPECT_THROW(b.Load(junk), Error);
}

// End to end: a contextual bandit (gamma = 0). The observation carries one
// number c in [-1, 1] (the rest is 0) and the reward -(a0 - 0.5 c)^2 -
// (a1 + 0.3)^2 peaks at a = (0.5 c, -0.3): the critic must fit it and the
// actor must learn the state-dependent best action.
TEST(DdpgLearner, LearnsTheBestActionOfABandit) {
  DdpgLearnerParams p;
  p.gamma = 0.0;
  p.actor_lr = 3e-4;
  DdpgLearner learner(p, 21);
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
