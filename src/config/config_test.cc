#include "config/config.h"

#include <cfloat>
#include <climits>
#include <cmath>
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
  EXPECT_EQ(ErrorOf([&] { ResolveConfig(f, {}); }), f + ":4: unknown key 'vehicle.wheel_base' (did you mean vehicle.wheelbase?)");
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
  EXPECT_EQ(ErrorOf([&] { ResolveConfig(f, {}); }), f + ":5: learner.gamma = 1.5: must be in [0, 1]");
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
            "--set stan\\r\\rley.k=1: unknown key 'stan\\r\\rley.k' (did you mean stanley.k?)");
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

// Every value a setting accepts is written into a config.toml that loads
// back to the same config: checked at each integer setting's extremes, where
// a uint64 above 2^63 - 1 once was accepted but could not be read again.
TEST(Config, EveryAcceptedIntegerExtremeRoundTrips) {
  int checked = 0;
  for (const ConfigField& f : ConfigFields()) {
    Config probe;
    const ConfigField::Ref ref = f.ref(probe);
    std::vector<std::string> values;
    if (std::holds_alternative<std::uint64_t*>(ref))
      values = {"0", "9223372036854775807", "9223372036854775808", "18446744073709551615"};
    else if (std::holds_alternative<int*>(ref))
      values = {"-2147483647", "0", "2147483647"};
    for (const std::string& v : values) {
      Config c;
      try {
        c = ResolveConfig("", {f.name() + "=" + v});
      } catch (const Error& e) {
        // Refused is fine, but only with a message naming the setting.
        EXPECT_NE(std::string(e.what()).find(f.name()), std::string::npos) << e.what();
        continue;
      }
      const std::string text = ConfigToToml(c);
      const std::string file = Write("extreme.toml", text);
      std::string again;
      EXPECT_EQ(ErrorOf([&] { again = ConfigToToml(ResolveConfig(file, {})); }), "(no error)") << f.name() << "=" << v;
      EXPECT_EQ(again, text) << f.name() << "=" << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, 5);
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"perturb.seed=9223372036854775808"}); })
                .find("perturb.seed = 9223372036854775808: at most 2^63 - 1"),
            std::string::npos);
}

// The test seeds are first_seed + k: no setting makes them wrap around to
// training seeds, however the parameters are given.
TEST(Config, TestSeedsNeverWrapAroundToTrainingSeeds) {
  EvalParams p;
  p.tracks = 10;
  p.first_seed = 18446744073709551615ULL;
  EXPECT_NE(p.Validate().find("eval.first_seed"), std::string::npos);
  p.first_seed = kMaxConfigInteger;
  EXPECT_EQ(p.Validate(), "");
  EXPECT_NE(ErrorOf([] { ResolveConfig("", {"eval.first_seed=18446744073709551610"}); }).find("eval.first_seed = "),
            std::string::npos);
}

// ---- ranges: every setting's, from the one table --------------------------

bool IsInteger(const ConfigField::Ref& ref) {
  return std::holds_alternative<int*>(ref) || std::holds_alternative<std::uint64_t*>(ref);
}

// `v` as --set writes it for the setting's type; "" if the type cannot hold it.
std::string NumberText(const ConfigField::Ref& ref, double v) {
  if (std::holds_alternative<double*>(ref)) return FormatExact(v);
  if (std::holds_alternative<int*>(ref))
    return v >= -2147483647.0 && v <= 2147483647.0 ? std::to_string(static_cast<long long>(v)) : "";
  return v >= 0.0 && v < 1.8e19 ? std::to_string(static_cast<unsigned long long>(v)) : "";
}

// The next double from v towards `to`, kept out of the subnormals (which
// --set refuses as out of a double's range).
double Next(double v, double to) {
  const double n = std::nextafter(v, to);
  return n != 0.0 && std::abs(n) < DBL_MIN ? std::copysign(DBL_MIN, n) : n;
}

// The nearest value beyond a bound (the bound itself if it is exclusive),
// and the nearest one within it (the bound itself if it is inclusive).
double Outside(const Bound& b, bool low, bool integer) {
  if (b.kind == Bound::kExclusive) return b.value;
  if (integer) return low ? b.value - 1 : b.value + 1;
  return Next(b.value, low ? -INFINITY : INFINITY);
}
double Inside(const Bound& b, bool low, bool integer) {
  if (b.kind == Bound::kInclusive) return b.value;
  if (integer) return low ? b.value + 1 : b.value - 1;
  return Next(b.value, low ? INFINITY : -INFINITY);
}

// The setting set to `text` on the defaults: "" if accepted, else the
// message. An accepted value leaves every setting in range; a refused one
// is what Validate and ResolveConfig report, naming the setting and --set.
std::string Verdict(const ConfigField& f, const std::string& text) {
  Config cfg;
  ApplyOverride(f.name() + "=" + text, &cfg);
  const std::string err = f.Check(cfg);
  if (err.empty()) {
    for (const ConfigField& g : ConfigFields()) EXPECT_EQ(g.Check(cfg), "") << f.name() << "=" << text;
    return err;
  }
  EXPECT_EQ(err.rfind(f.name() + " = ", 0), 0u) << err;
  EXPECT_EQ(cfg.Validate(), err);
  EXPECT_EQ(ErrorOf([&] { ResolveConfig("", {f.name() + "=" + text}); }), "--set " + f.name() + "=" + text + ": " + err);
  return err;
}

TEST(ConfigRanges, EverySettingHasARangeOfItsTypeOrIsExplicitlyUnbounded) {
  for (const ConfigField& f : ConfigFields()) {
    Config cfg;
    const ConfigField::Ref ref = f.ref(cfg);
    const Range& r = f.range;
    ASSERT_NE(r.kind(), Range::kUndeclared) << f.name();
    if (std::holds_alternative<bool*>(ref)) {
      EXPECT_EQ(r.kind(), Range::kAny) << f.name();
    } else if (std::holds_alternative<std::string*>(ref)) {
      EXPECT_EQ(r.kind(), Range::kStrings) << f.name();
    } else if (r.kind() == Range::kNumbers) {
      EXPECT_TRUE(r.lo().kind != Bound::kUnbounded || r.hi().kind != Bound::kUnbounded) << f.name();
      for (const Bound* b : {&r.lo(), &r.hi()})  // integer settings have integer bounds
        if (IsInteger(ref) && b->kind != Bound::kUnbounded) {
          EXPECT_EQ(b->value, std::floor(b->value)) << f.name();
        }
    } else {
      EXPECT_EQ(r.kind(), Range::kAny) << f.name();
    }
    EXPECT_EQ(f.Check(cfg), "") << f.name();  // every default is in its range
  }
}

TEST(ConfigRanges, EachBoundRefusesTheValueJustBeyondItAndAcceptsTheOneJustWithin) {
  int bounds = 0;
  for (const ConfigField& f : ConfigFields()) {
    Config cfg;
    const ConfigField::Ref ref = f.ref(cfg);
    const Range& r = f.range;
    if (r.kind() == Range::kNumbers) {
      const bool integer = IsInteger(ref);
      for (bool low : {true, false}) {
        const Bound& b = low ? r.lo() : r.hi();
        if (b.kind == Bound::kUnbounded) {  // far out on an open side is accepted
          const std::string far = NumberText(ref, low ? -1e300 : 1e300);
          if (!far.empty()) {
            EXPECT_EQ(Verdict(f, far), "") << f.name() << "=" << far;
          }
          continue;
        }
        ++bounds;
        const std::string out = NumberText(ref, Outside(b, low, integer));
        const std::string in = NumberText(ref, Inside(b, low, integer));
        if (!out.empty()) {
          const std::string err = Verdict(f, out);
          EXPECT_NE(err, "") << f.name() << "=" << out;
          EXPECT_NE(err.find(": must be "), std::string::npos) << err;
        }
        EXPECT_EQ(Verdict(f, in), "") << f.name() << "=" << in;
      }
      if (r.has_off()) {
        EXPECT_EQ(Verdict(f, NumberText(ref, r.off())), "") << f.name();
      }
    } else if (r.kind() == Range::kStrings) {
      for (const std::string& v : r.values()) EXPECT_EQ(Verdict(f, v), "") << f.name() << "=" << v;
      EXPECT_EQ(Verdict(f, *std::get<std::string*>(ref)), "") << f.name();  // the default (a registry's name)
      EXPECT_NE(Verdict(f, "no-such-value"), "") << f.name();
    } else if (std::holds_alternative<bool*>(ref)) {
      EXPECT_EQ(Verdict(f, "true"), "") << f.name();
      EXPECT_EQ(Verdict(f, "false"), "") << f.name();
    } else {  // any number of the type
      for (double v : {-1e300, 0.0, 1e300})
        if (const std::string t = NumberText(ref, v); !t.empty()) {
          EXPECT_EQ(Verdict(f, t), "") << f.name() << "=" << t;
        }
    }
  }
  EXPECT_GT(bounds, 200) << bounds;  // the loop reached every bounded setting (258 sides)
}

TEST(ConfigRanges, MessagesSayTheKeyTheValueAndTheRange) {
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"mpc.horizon=201"}); }), "--set mpc.horizon=201: mpc.horizon = 201: must be in [1, 200]");
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"vehicle.model=bicycle"}); }),
            "--set vehicle.model=bicycle: vehicle.model = \"bicycle\": must be \"kinematic\" or \"dynamic\"");
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"path.max_lateral_accel=0.4"}); }),
            "--set path.max_lateral_accel=0.4: path.max_lateral_accel = 0.4: must be 0 (off) or in [0.5, 30] m/s^2");
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"reward.w_cte=-1"}); }), "--set reward.w_cte=-1: reward.w_cte = -1: must be >= 0");
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"shield.fallback=autopilot"}); }),
            "--set shield.fallback=autopilot: shield.fallback = \"autopilot\": must be one of pure_pursuit, stanley, mpc "
            "(a registered controller)");
  // A range shared by two settings (the randomisation draws within the perturbation's).
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"train.randomize.friction_max=2"}); }),
            "--set train.randomize.friction_max=2: train.randomize.friction_max = 2: must be in [0.1, 1.5]");
  // A rule between settings is Validate's, after the ranges.
  EXPECT_EQ(ErrorOf([] { ResolveConfig("", {"shield.hold_time=2"}); }),
            "--set shield.hold_time=2: shield.hold_time = 2: must be <= shield.horizon");
}

TEST(ConfigRanges, TheListingShowsEveryRange) {
  const std::string text = ConfigToToml(Config{}, TomlComments::kHelpAndRanges);
  for (const ConfigField& f : ConfigFields())
    EXPECT_NE(text.find("# " + f.help + "\n# allowed: " + f.RangeText() + "\n" + f.key + " = "), std::string::npos)
        << f.name();
  for (const char* shown : {"# allowed: [1, 200]\nhorizon = 30\n", "# allowed: [0.001, 1] s\ndt = 0.1\n",
                            "# allowed: \"kinematic\" or \"dynamic\"\nmodel = \"kinematic\"\n",
                            "# allowed: >= 1000000000000\nfirst_seed = 1000000000000\n",
                            "# allowed: true or false\nbatch_norm = true\n", "# allowed: any integer >= 0\nseed = 0\n"})
    EXPECT_NE(text.find(shown), std::string::npos) << shown;
  // It loads back as the same config, and the saved files stay without ranges.
  const Config back = ResolveConfig(Write("listing.toml", text), {});
  EXPECT_EQ(ConfigToToml(back), ConfigToToml(Config{}));
  EXPECT_EQ(ConfigToToml(Config{}).find("# allowed: "), std::string::npos);
}

}  // namespace
}  // namespace pf
