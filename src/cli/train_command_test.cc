// `pathfollow train`'s shortcuts (--algorithm, --seed, --tensorboard) and
// its help.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "agent/policy.h"
#include "common/io.h"
#include "config/config.h"
#include "support/shell_test_support.h"

namespace {

pf::ShellRun Cli(const std::string& args) { return pf::RunShell(std::string(PATHFOLLOW_CLI) + " " + args + " 2>&1"); }

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/train_command_" + name;
  std::filesystem::remove_all(d);
  return d;
}

const char* kTiny =
    " --quiet --no-eval --set train.epochs=1 --set train.episodes_per_epoch=2 --set train.initial_explore_episodes=1"
    " --set ddpg.learning_starts=64 --set train.validate_every=1 --set train.validation_tracks=1"
    " --set path.length=60";

TEST(TrainCommand, HelpNamesEveryLearner) {
  const pf::ShellRun r = Cli("train --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out.find("train a DDPG agent"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("DDPG, TD3 or SAC"), std::string::npos) << r.out;
  for (const char* o : {"--algorithm", "--seed", "--tensorboard"}) EXPECT_NE(r.out.find(o), std::string::npos) << o;
}

// The shortcut is the setting: the run's config.toml is the one --set
// writes, and the policy is named by its algorithm.
TEST(TrainCommand, ShortcutsAreTheirSettings) {
  const std::string a = Dir("shortcut"), b = Dir("set");
  const pf::ShellRun ra = Cli("train --out " + a + kTiny + " --algorithm td3 --seed 3 --tensorboard");
  ASSERT_EQ(ra.status, 0) << ra.out;
  const pf::ShellRun rb = Cli("train --out " + b + kTiny +
                              " --set agent.algorithm=td3 --set train.seed=3 --set train.tensorboard=true");
  ASSERT_EQ(rb.status, 0) << rb.out;
  EXPECT_EQ(pf::ReadFile(a + "/config.toml"), pf::ReadFile(b + "/config.toml"));
  const pf::Config cfg = pf::ResolveConfig(a + "/config.toml", {});
  EXPECT_EQ(cfg.train.learner.algorithm, "td3");
  EXPECT_EQ(cfg.train.seed, 3u);
  EXPECT_TRUE(cfg.train.tensorboard);
  EXPECT_TRUE(std::filesystem::exists(a + "/tensorboard"));
  EXPECT_EQ(pf::PolicyController(a + "/policy.safetensors").name(), "td3");
  // The same numbers either way (but the wall times in progress.csv).
  EXPECT_EQ(pf::ReadFile(a + "/policy.safetensors"), pf::ReadFile(b + "/policy.safetensors"));
}

TEST(TrainCommand, ShortcutErrorsNameTheSetting) {
  const std::string d = Dir("errors");
  pf::ShellRun r = Cli("train --out " + d + kTiny + " --algorithm ppo");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("agent.algorithm"), std::string::npos) << r.out;
  r = Cli("train --out " + d + kTiny + " --seed x");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("train.seed"), std::string::npos) << r.out;
  r = Cli("train --out " + d + kTiny + " --seed 3 --set train.seed=4");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("--seed and --set train.seed=4"), std::string::npos) << r.out;
  r = Cli("train --resume " + d + " --algorithm td3");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("--algorithm"), std::string::npos) << r.out;
}

}  // namespace
