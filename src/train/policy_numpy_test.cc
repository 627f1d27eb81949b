// The policy file is readable with numpy alone: python/read_policy.py (run by
// Debian's python3 with numpy) must compute the same actions as the C++
// PolicyController on real observations.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <cmath>
#include <sstream>

#include <gtest/gtest.h>

#include "agent/adaptive_mpc.h"
#include "agent/policy.h"
#include "train/trainer.h"
#include "common/io.h"

namespace pf {
namespace {

// With an action history the reader keeps its own, as PolicyController does.
// A residual policy (agent/residual.h): the rows carry the base's action,
// the reader combines it with the network's correction as the C++ does.
struct Variant {
  int action_history;
  const char* residual_base;
};
class PolicyFile : public ::testing::TestWithParam<Variant> {};

TEST_P(PolicyFile, NumpyReaderGivesTheSameActions) {
  if (std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") != 0)
    GTEST_SKIP() << "Debian's python3-numpy is not installed (scripts/install_deps.sh installs it)";
  const Variant v = GetParam();
  const std::string dir =
      ::testing::TempDir() + "/numpy_policy_" + std::to_string(v.action_history) + "_" + v.residual_base;
  std::filesystem::remove_all(dir);
  Config cfg;
  cfg.env.action_history = v.action_history;
  cfg.train.residual.base = v.residual_base;
  cfg.policy.delay_compensation = 0.1;  // what a residual policy's base is told
  cfg.train.epochs = 1;
  cfg.train.episodes_per_epoch = 8;
  cfg.train.initial_explore_episodes = 3;
  cfg.train.learning_starts = 64;
  TrainOptions o;
  o.run_dir = dir;
  o.progress_line = false;
  const TrainSummary s = Train(cfg, o);
  // A short run leaves the output layers near their U(-1e-6, 1e-6) start, so
  // every action would be ~0 and prove nothing: give every tensor random
  // values of a realistic size (running variances positive) first.
  TensorFile tf = LoadTensorFile(s.policy_file);
  Rng rng(17);
  for (nn::Tensor& t : tf.tensors) {
    const bool var = t.name.find("running_var") != std::string::npos;
    for (float& v : t.data) v = var ? static_cast<float>(rng.Uniform(0.5, 2.0)) : static_cast<float>(rng.Uniform(-0.3, 0.3));
  }
  const std::string file = dir + "/random.safetensors";
  SaveTensorFile(tf, file);
  PolicyController policy(file, cfg.policy);

  // Observations from a real episode, and the C++ actions on them.
  PathFollowEnv env = MakeEnv(cfg);
  env.Reset(std::uint64_t{5});
  policy.Reset(env.control_input());
  const bool residual = cfg.train.residual.active();
  std::string obs_csv;
  std::vector<Action> expected;
  for (int k = 0; k < 20 && !env.done(); ++k) {
    const Observation& ob = env.observation();
    for (int i = 0; i < kObsSize; ++i) obs_csv += (i ? "," : "") + FormatExact(ob[i]);
    if (residual) {
      expected.push_back(policy.Act(env.control_input()));
      obs_csv += "," + FormatExact(policy.base_action()[0]) + "," + FormatExact(policy.base_action()[1]);
    } else {
      expected.push_back(policy.ActOnObservation(ob));
    }
    obs_csv += "\n";
    env.Step(residual ? expected.back() : Action{0.5 * expected.back()[0], 0.0});
  }
  WriteFileAtomic(dir + "/obs.csv", obs_csv);
  const std::string cmd = std::string("/usr/bin/python3 ") + PATHFOLLOW_SOURCE_DIR + "/python/read_policy.py " + file +
                          " " + dir + "/obs.csv > " + dir + "/actions.csv";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::istringstream in(ReadFile(dir + "/actions.csv"));
  std::string line;
  std::size_t row = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(row, expected.size());
    const double a0 = std::stod(line.substr(0, line.find(','))), a1 = std::stod(line.substr(line.find(',') + 1));
    EXPECT_NEAR(a0, expected[row][0], 2e-5) << "row " << row;
    EXPECT_NEAR(a1, expected[row][1], 2e-5) << "row " << row;
    ++row;
  }
  EXPECT_EQ(row, expected.size());
  double largest = 0.0;
  for (const Action& a : expected) largest = std::max({largest, std::abs(a[0]), std::abs(a[1])});
  EXPECT_GT(largest, 0.1) << "the actions compared must not all be near zero";
  EXPECT_EQ(policy.settings().action_history, v.action_history);
  EXPECT_EQ(policy.settings().residual.has_value(), residual);
}

INSTANTIATE_TEST_SUITE_P(Variants, PolicyFile,
                         ::testing::Values(Variant{0, "none"}, Variant{2, "none"}, Variant{2, "stanley"},
                                           Variant{0, "mpc"}),
                         [](const auto& info) {
                           return "history" + std::to_string(info.param.action_history) + "_" +
                                  info.param.residual_base;
                         });

// The adaptive MPC's estimator (agent/adaptive_mpc.h): on the windows of a
// real episode under a slow actuator, the reader's estimates are the C++'s.
TEST(AdaptiveMpcFile, NumpyReaderGivesTheSameEstimates) {
  if (std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") != 0)
    GTEST_SKIP() << "Debian's python3-numpy is not installed (scripts/install_deps.sh installs it)";
  const std::string file = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/adaptive_mpc/policy.safetensors";
  const AdaptiveMpcFile a = ReadAdaptiveMpc(LoadTensorFile(file), file);
  PolicyParams told;
  told.delay_compensation = 0.2;
  told.steer_lag = 0.27;
  told.accel_lag = 0.1;
  AdaptiveMpcController mpc(a.mpc, a.estimator, a.net, told);
  Config cfg;
  cfg.perturb.action_delay = 0.3;
  cfg.perturb.steer_lag = 0.4;
  PathFollowEnv env = MakeEnv(cfg);
  env.Reset(std::uint64_t{2000000000101});
  mpc.Reset(env.control_input());
  std::string csv;
  std::vector<std::array<double, 2>> expected;
  for (int k = 0; k < 40 && !env.done(); ++k) {
    const Action act = mpc.Act(env.control_input());
    const float* w = mpc.history().data();
    for (int i = 0; i < mpc.history().size(); ++i) csv += (i ? "," : "") + FormatExact(w[i]);
    csv += "\n";
    expected.push_back(a.net->Estimate(w));
    env.Step(act);
  }
  const std::string dir = ::testing::TempDir() + "/numpy_estimator";
  std::filesystem::create_directories(dir);
  WriteFileAtomic(dir + "/windows.csv", csv);
  const std::string cmd = std::string("/usr/bin/python3 ") + PATHFOLLOW_SOURCE_DIR + "/python/read_policy.py " + file +
                          " " + dir + "/windows.csv > " + dir + "/estimates.csv";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::istringstream in(ReadFile(dir + "/estimates.csv"));
  std::string line;
  std::size_t row = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(row, expected.size());
    EXPECT_NEAR(std::stod(line.substr(0, line.find(','))), expected[row][0], 1e-5) << "row " << row;
    EXPECT_NEAR(std::stod(line.substr(line.find(',') + 1)), expected[row][1], 1e-5) << "row " << row;
    ++row;
  }
  EXPECT_EQ(row, expected.size());
  EXPECT_GT(expected.back()[0], 0.2) << "the last window's estimate should see the slow car";
}

}  // namespace
}  // namespace pf
