#include "config/config.h"

#include <fstream>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/io.h"
#include "support/error_of.h"

namespace pf {
namespace {

std::string Write(const std::string& name, const std::string& content) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << content;
  return path;
}

using test::ErrorOf;

TEST(Config, DefaultsAreValid) { EXPECT_EQ(Config{}.Validate(), ""); }

TEST(Config, FileOverridesDefaults) {
  const std::string f = Write("ok.toml", "[vehicle]\ndt = 0.05\nmax_accel = 4\n[ddpg]\nbatch_norm = false\n");
  const Config c = ResolveConfig(f, {});
  EXPECT_DOUBLE_EQ(c.vehicle.dt, 0.05);
  EXPECT_DOUBLE_EQ(c.vehicle.max_accel, 4.0);  // an integer is accepted for a number
  EXPECT_FALSE(c.train.learner.batch_norm);
  EXPECT_DOUBLE_EQ(c.vehicle.wheelbase, 2.7);
}

TEST(Config, SetOverridesTheFile) {
  const std::string f = Write("ok2.toml", "[vehicle]\ndt = 0.05\n");
  const Config c = ResolveConfig(f, {"vehicle.dt=0.02", "train.epochs=3", "eval.first_seed=1000000000005"});
  EXPECT_DOUBLE_EQ(c.vehicle.dt, 0.02);
  EXPECT_EQ(c.train.epochs, 3);
  EXPECT_EQ(c.eval.first_seed, 1000000000005ULL);
}

TEST(Config, UnknownKeyNamesFileLineAndKey) {
  const std::string f = Write("bad_key.toml", "[vehicle]\ndt = 0.1\n\nwheel_base = 3\n");
  EXPECT_EQ(ErrorOf([&] { ResolveConfig(f, {}); }), f + ":4: unknown key 'vehicle.wheel_base'");
}

TEST(Config, UnknownSection) {
  const std::string f = Write("bad_sec.toml", "[vehicel]\ndt = 0.1\n");
  EXPECT_NE(ErrorOf([&] { ResolveConfig(f, {}); }).find(f + ":1: unknown section [vehicel]"), std::string::npos);
}

TEST(Config, WrongTypeAndOutOfRange) {
  const std::string f = Write("bad_type.toml", "[train]\nepochs = \"ten\"\n");
  EXPECT_NE(ErrorOf([&] { ResolveConfig(f, {}); }).find(":2: train.epochs expects an integer"), std::string::npos);
  const std::string g = Write("bad_range.toml", "[vehicle]\ndt = -0.1\n");
  EXPECT_NE(ErrorOf([&] { ResolveConfig(g, {}); }).find("vehicle.dt"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"ddpg.gamma=1.5"}); }).find("ddpg.gamma"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"eval.first_seed=5"}); }).find("eval.first_seed"), std::string::npos);
}

TEST(Config, OutOfRangeNamesWhereTheValueWasSet) {
  const std::string f = Write("range_line.toml", "[vehicle]\nwheelbase = 2.7\n\n[ddpg]\ngamma = 1.5\n");
  EXPECT_EQ(ErrorOf([&] { ResolveConfig(f, {}); }), f + ":5: ddpg.gamma = 1.5: must be in [0, 1]");
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"vehicle.dt=1e-300"}); }),
            "--set vehicle.dt=1e-300: vehicle.dt = 1e-300: must be in [0.001, 1] s");
  // A later --set is where the value came from, not the file.
  EXPECT_EQ(ErrorOf([&] { ResolveConfig(f, {"ddpg.gamma=2"}); }).rfind("--set ddpg.gamma=2: ", 0), 0u);
}

TEST(Config, TomlSyntaxErrorNamesTheLine) {
  const std::string f = Write("syntax.toml", "[vehicle]\ndt = = 0.1\n");
  EXPECT_NE(ErrorOf([&] { ResolveConfig(f, {}); }).find(f + ":2:"), std::string::npos);
}

TEST(Config, BadOverrides) {
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"vehicle.dt"}); }).find("expected section.key=value"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"vehicle.foo=1"}); }).find("unknown key 'vehicle.foo'"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"vehicle.dt=abc"}); }).find("expects a finite number"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"vehicle.dt=nan"}); }).find("expects a finite number"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"ddpg.batch_norm=yes"}); }).find("true or false"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"train.epochs=2.5"}); }).find("an integer"), std::string::npos);
}

// Found by fuzzing (tests/fuzz/regressions/config_*): control characters
// quoted from the input stay one line, and a dt of 0 is refused as vehicle.dt
// before the checks that divide by it run.
TEST(Config, ErrorsStayOneLineAndChecksRunInOrder) {
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"stan\r\rley.k=1"}); }),
            "--set stan\\r\\rley.k=1: unknown key 'stan\\r\\rley.k'");
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"train.select_policy=be\nst"}); }),
            "--set train.select_policy=be\\nst: train.select_policy = \"be\\nst\": must be \"best\" or \"last\"");
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"vehicle.dt=0", "perturb.action_delay=0.1"}); }).find("vehicle.dt = 0"),
            std::string::npos);
}

// train.threads (the two-thread update step) was removed; files written
// while it existed hold threads = 1, which is still accepted and ignored.
TEST(Config, RemovedThreadsSettingLoadsOnlyAsOne) {
  const std::string one = Write("threads_one.toml", "[train]\nepochs = 3\nthreads = 1\n");
  Config want;
  want.train.epochs = 3;
  EXPECT_EQ(ConfigToToml(ResolveConfig(one, {})), ConfigToToml(want));
  const std::string two = Write("threads_two.toml", "[train]\nepochs = 3\nthreads = 2\n");
  EXPECT_EQ(ErrorOf([&] { ResolveConfig(two, {}); }),
            two + ":3: train.threads was removed: one thread is the only path (docs/algorithms.md); only threads = 1 "
                  "is still accepted (and ignored)");
  const std::string text = Write("threads_text.toml", "[train]\nthreads = \"1\"\n");
  EXPECT_NE(ErrorOf([&] { ResolveConfig(text, {}); }).find(":2: train.threads was removed"), std::string::npos);
  EXPECT_EQ(ConfigToToml(Config{}).find("threads"), std::string::npos);
  // A shipped model's config.toml, written with the setting, still loads.
  const std::string shipped = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/config.toml";
  ASSERT_NE(ReadFile(shipped).find("\nthreads = 1\n"), std::string::npos);
  EXPECT_EQ(ErrorOf([&] { ResolveConfig(shipped, {}); }), "(no error)");
}

TEST(Config, MissingFile) {
  EXPECT_NE(ErrorOf([] { ResolveConfig("/no/such/config.toml", {}); }).find("/no/such/config.toml"),
            std::string::npos);
}

TEST(Config, ResolvedTomlRoundTrips) {
  Config c = ResolveConfig("", {"vehicle.dt=0.05", "ddpg.batch_norm=false", "train.seed=7", "ddpg.tau=0.001"});
  const std::string text = ConfigToToml(c);
  const std::string f = Write("resolved.toml", text);
  const Config d = ResolveConfig(f, {});
  EXPECT_EQ(ConfigToToml(d), text);
  EXPECT_DOUBLE_EQ(d.vehicle.dt, 0.05);
  EXPECT_FALSE(d.train.learner.batch_norm);
  EXPECT_EQ(d.train.seed, 7u);
  // Every field appears, with its help.
  for (const ConfigField& field : ConfigFields()) {
    EXPECT_NE(text.find("\n" + field.key + " = "), std::string::npos) << field.name();
    EXPECT_NE(text.find("# " + field.help), std::string::npos) << field.name();
  }
}

}  // namespace
}  // namespace pf
