// The learner's settings are [learner]; [ddpg], their old name, still loads.
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/io.h"
#include "config/config.h"

namespace pf {
namespace {

namespace fs = std::filesystem;

std::string Write(const std::string& name, const std::string& text) {
  const std::string f = ::testing::TempDir() + "/learner_section_" + name;
  WriteFileAtomic(f, text);
  return f;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// Every config file the repository ships that names [ddpg] (the models'
// config.toml, configs/): it loads, and to the same config as its text
// with [learner] instead.
TEST(LearnerSection, OldFilesLoadToTheIdenticalConfig) {
  int files = 0;
  for (const char* root : {"models", "configs", "tracks"}) {
    for (const auto& e : fs::recursive_directory_iterator(std::string(PATHFOLLOW_SOURCE_DIR) + "/" + root)) {
      if (e.path().extension() != ".toml") continue;
      const std::string text = ReadFile(e.path().string());
      if (text.find("[ddpg]") == std::string::npos) continue;
      Config old_cfg, new_cfg;
      try {
        LoadConfigFile(e.path().string(), &old_cfg);
      } catch (const Error& err) {
        continue;  // not a config (a sweep or conditions file): LoadSweepFile's and the studies' tests
      }
      LoadConfigFile(Write("renamed.toml", std::regex_replace(text, std::regex("\\[ddpg\\]"), "[learner]")),
                     &new_cfg);
      EXPECT_EQ(ConfigToToml(old_cfg), ConfigToToml(new_cfg)) << e.path();
      ++files;
    }
  }
  EXPECT_GE(files, 10) << "the shipped models' config.toml";
}

TEST(LearnerSection, SavedConfigsUseTheNewName) {
  const std::string toml = ConfigToToml(Config{});
  EXPECT_NE(toml.find("\n[learner]\n"), std::string::npos);
  EXPECT_EQ(toml.find("[ddpg]"), std::string::npos);
  // A saved config loads back to itself.
  Config c = ResolveConfig("", {"ddpg.gamma=0.9", "learner.tau=0.01"});
  Config back = ResolveConfig(Write("saved.toml", ConfigToToml(c)), {});
  EXPECT_EQ(ConfigToToml(back), ConfigToToml(c));
  EXPECT_EQ(back.train.learner.gamma, 0.9);
}

TEST(LearnerSection, OldAndNewNamesAreOneSetting) {
  const Config a = ResolveConfig("", {"ddpg.gamma=0.9", "ddpg.learning_starts=500"});
  const Config b = ResolveConfig("", {"learner.gamma=0.9", "learner.learning_starts=500"});
  EXPECT_EQ(ConfigToToml(a), ConfigToToml(b));
  EXPECT_EQ(a.train.learner.gamma, 0.9);
  EXPECT_EQ(a.train.learning_starts, 500);
  // The later --set wins, whichever name it uses.
  EXPECT_EQ(ResolveConfig("", {"ddpg.gamma=0.9", "learner.gamma=0.8"}).train.learner.gamma, 0.8);
  // Errors name the setting by its name now, and where it was given.
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"ddpg.gamma=2"}); }).rfind("--set ddpg.gamma=2: learner.gamma = 2", 0), 0u)
      << ErrorOf([] { ResolveConfig("", {"ddpg.gamma=2"}); });
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"ddpg.gama=1"}); }).find("unknown key 'ddpg.gama'"), std::string::npos);
}

TEST(LearnerSection, BothNamesInOneFileAreAnError) {
  const std::string f = Write("both.toml", "[ddpg]\ngamma = 0.9\n\n[learner]\ngamma = 0.8\n");
  const std::string err = ErrorOf([&] { ResolveConfig(f, {}); });
  EXPECT_NE(err.find(f + ":5"), std::string::npos) << err;
  EXPECT_NE(err.find("learner.gamma is set twice"), std::string::npos) << err;
  EXPECT_NE(err.find(f + ":2"), std::string::npos) << err;
  EXPECT_NE(err.find("[ddpg] is the old name of [learner]"), std::string::npos) << err;
  // Different keys under the two names are fine.
  const Config c = ResolveConfig(Write("split.toml", "[ddpg]\ngamma = 0.9\n[learner]\ntau = 0.01\n"), {});
  EXPECT_EQ(c.train.learner.gamma, 0.9);
  EXPECT_EQ(c.train.learner.tau, 0.01);
}

}  // namespace
}  // namespace pf
