// Test support: the tensor files exchanged with the PyTorch reference
// scripts (tests/pytorch/tensor_io.py), random networks and batches, and the
// comparison of a learner's state tensors with the reference's.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "agent/learner.h"
#include "agent/replay_buffer.h"
#include "common/rng.h"
#include "support/golden.h"

namespace pf::testing {

// ---- tensor files shared with the Python reference (see tests/pytorch/tensor_io.py)

struct Record {
  std::vector<std::int64_t> shape;
  std::vector<double> data;
};
using Records = std::map<std::string, Record>;

inline void WriteRecords(const std::string& path, const std::vector<std::pair<std::string, Record>>& recs) {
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

inline Records ReadRecords(const std::string& path) {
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

inline bool TorchAvailable() { return std::system("/usr/bin/python3 -c 'import torch' > /dev/null 2>&1") == 0; }

// Random but well-scaled values for every network tensor, so that no
// gradient is negligible (the default last-layer init of 1e-6 would hide
// most of the step) and the targets differ from the online networks.
inline void RandomiseNetworks(LearnerT<double>& learner, Rng& rng) {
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

inline ReplayBatchT<double> RandomBatch(Rng& rng, int obs_dim, int n) {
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

inline Record ToRecord(const nn::Mat<double>& m, int n, bool per_sample_row) {
  // Our batches are [features, n] column-major, i.e. [n, features] row-major.
  Record r;
  r.shape = {n, per_sample_row ? static_cast<std::int64_t>(m.rows()) : 1};
  r.data.assign(m.data(), m.data() + m.rows() * n);
  return r;
}

// The batch's fields as records "<prefix>obs", "<prefix>action", ...
inline void AddBatch(const std::string& prefix, const ReplayBatchT<double>& b,
                     std::vector<std::pair<std::string, Record>>* in) {
  in->push_back({prefix + "obs", ToRecord(b.obs, b.size, true)});
  in->push_back({prefix + "action", ToRecord(b.action, b.size, true)});
  in->push_back({prefix + "reward", ToRecord(b.reward, b.size, false)});
  in->push_back({prefix + "next_obs", ToRecord(b.next_obs, b.size, true)});
  in->push_back({prefix + "done", ToRecord(b.done, b.size, false)});
}

// The initial state (every non-Adam state tensor) as records "init/<name>".
inline void AddInitialState(LearnerT<double>& learner, std::vector<std::pair<std::string, Record>>* in) {
  for (const auto& t : learner.StateTensors()) {
    if (t.name.find("_adam/") != std::string::npos) continue;
    in->push_back({"init/" + t.name, {t.shape, std::vector<double>(t.data, t.data + t.size)}});
  }
}

// The first records of every reference script's input: "config" (the
// shared hyperparameters and widths, the number of steps, then the
// algorithm's own `extra` values) and the initial state of `learner`, whose
// networks are first randomised with `rng`.
inline std::vector<std::pair<std::string, Record>> ReferenceInput(LearnerT<double>& learner, const LearnerParams& p,
                                                                  const NetworkShape& shape, int steps,
                                                                  const std::vector<double>& extra, Rng& rng) {
  RandomiseNetworks(learner, rng);
  std::vector<double> config = {p.gamma, p.tau, p.actor_lr, p.critic_lr, p.critic_weight_decay,
                                shape.batch_norm ? 1.0 : 0.0, double(shape.obs_dim), double(shape.actor_hidden),
                                double(shape.actor_head_hidden), double(shape.critic_hidden), double(steps)};
  config.insert(config.end(), extra.begin(), extra.end());
  std::vector<std::pair<std::string, Record>> in;
  in.push_back({"config", {{static_cast<std::int64_t>(config.size())}, config}});
  AddInitialState(learner, &in);
  return in;
}

// Writes `in` to a temporary file, runs tests/pytorch/<script> on it and
// returns what it wrote (the files are removed unless
// PF_KEEP_REFERENCE_FILES is set).
inline Records RunReferenceScript(const std::string& script, const std::string& tag,
                                  const std::vector<std::pair<std::string, Record>>& in) {
  const std::string base = ::testing::TempDir() + "pf_ref_" + tag + "_" + std::to_string(::getpid());
  WriteRecords(base + ".in", in);
  const std::string cmd = std::string("/usr/bin/python3 ") + PATHFOLLOW_SOURCE_DIR + "/tests/pytorch/" + script +
                          " " + base + ".in " + base + ".out";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  Records ref = ReadRecords(base + ".out");
  if (!std::getenv("PF_KEEP_REFERENCE_FILES")) {
    std::remove((base + ".in").c_str());
    std::remove((base + ".out").c_str());
  }
  return ref;
}

// The agreement with PyTorch, relative (max |diff| / max |ref| per tensor).
// 1e-10 in a build with the shipped results' arithmetic (the default build);
// other builds (the sanitizer build, another ISA level, other inlining)
// round differently, and a few gradients are sums that cancel to a small
// value (SAC's accel.out.bias: 2.4e-10 under ASan/UBSan against 7.5e-12 in
// Release), so there 1e-9.
inline double ReferenceTolerance() { return test::ShippedArithmetic().exact ? 1e-10 : 1e-9; }

// Every state tensor of `learner` against "<pre><name>" of the reference, to
// ReferenceTolerance(), and the stats; also that the reference holds nothing
// else (beside `extra_scalars` scalars). Prints the worst difference.
inline void ExpectStateMatches(LearnerT<double>& learner, const Records& ref, const std::string& pre,
                               int extra_scalars = 0) {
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
    EXPECT_LE(rel, ReferenceTolerance()) << pre << t.name << ": max |diff| " << max_diff << " (max |ref| " << max_ref << ")";
    ++compared;
  }
  EXPECT_EQ(compared + 3 + extra_scalars, static_cast<int>(std::count_if(ref.begin(), ref.end(), [&](const auto& r) {
              return r.first.rfind(pre, 0) == 0;
            })));
  auto stat = [&](const char* name) { return ref.at(pre + name).data[0]; };
  const LearnerStats& st = learner.stats();
  EXPECT_NEAR(st.critic_loss, stat("critic_loss"), ReferenceTolerance() * std::abs(stat("critic_loss")));
  EXPECT_NEAR(st.actor_loss, stat("actor_loss"), ReferenceTolerance() * std::max(1.0, std::abs(stat("actor_loss"))));
  EXPECT_NEAR(st.mean_q, stat("mean_q"), ReferenceTolerance() * std::max(1.0, std::abs(stat("mean_q"))));
  std::cout << pre << ": " << compared << " tensors match PyTorch, worst relative difference " << worst << " ("
            << worst_name << ")\n";
}

// ---- shared workloads

// No BatchNorm and every width different, so that a transposed weight
// cannot pass.
inline NetworkShape SmallShape() {
  NetworkShape s;
  s.batch_norm = false;
  s.obs_dim = 9;
  s.actor_hidden = 12;
  s.actor_head_hidden = 10;
  s.critic_hidden = 14;
  return s;
}

// The hyperparameters of the reference tests on the paper's networks:
// large rates and tau, so that a wrong step or Polyak average shows.
inline LearnerParams ReferenceStepParams(int batch_size = 16) {
  LearnerParams p;
  p.batch_size = batch_size;
  p.gamma = 0.9;
  p.tau = 0.1;
  p.actor_lr = 1e-3;
  p.critic_lr = 2e-3;
  p.critic_weight_decay = 0.01;
  return p;
}

// `count` random transitions (observations and actions in [-1, 1], 10 %
// done) in a buffer of `capacity`.
inline ReplayBuffer FilledBuffer(std::size_t capacity, std::size_t count, std::uint64_t seed) {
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

}  // namespace pf::testing
