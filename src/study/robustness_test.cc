#include "study/robustness.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/io.h"

namespace pf {
namespace {

std::vector<Condition> TwoConditions() {
  return {Condition{"nominal", "nominal", 0.0, {}},
          Condition{"delay 0.2 s", "action_delay", 0.2, {"perturb.action_delay=0.2"}}};
}

EvalParams TwoTracks() {
  EvalParams p;
  p.tracks = 2;
  return p;
}

TEST(Robustness, SameResultsWithOneOrTwoThreadsAndOneRowPerPair) {
  const std::vector<Entrant> entrants = DefaultEntrants({});
  const RobustnessResult a = RunRobustness(Config{}, TwoConditions(), entrants, TwoTracks(), 1, nullptr);
  const RobustnessResult b = RunRobustness(Config{}, TwoConditions(), entrants, TwoTracks(), 2, nullptr);
  EXPECT_EQ(RobustnessCsv(a), RobustnessCsv(b));
  EXPECT_EQ(a.rows.size(), 2 * entrants.size());
  // Header plus one line per (controller, condition).
  const std::string csv = RobustnessCsv(a);
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), 1 + a.rows.size());
}

TEST(Robustness, DelayCompensatedVariantsAreToldTheConditionsDelay) {
  const std::vector<Entrant> entrants = DefaultEntrants({});
  std::vector<std::string> names;
  for (const Entrant& e : entrants) names.push_back(e.name);
  EXPECT_EQ(names, (std::vector<std::string>{"pure_pursuit", "stanley", "stanley+dc", "mpc", "mpc+dc", "mpc+model",
                                              "mpc+kf"}));
  const RobustnessResult r = RunRobustness(Config{}, TwoConditions(), entrants, TwoTracks(), 2, nullptr);
  const std::size_t n = entrants.size();
  // In the paper's world the +dc and +model variants are the plain controllers.
  EXPECT_EQ(r.rows[1].result.average.avg_cte, r.rows[2].result.average.avg_cte);
  EXPECT_EQ(r.rows[3].result.average.avg_cte, r.rows[4].result.average.avg_cte);
  EXPECT_EQ(r.rows[3].result.average.avg_cte, r.rows[5].result.average.avg_cte);
  // Its Kalman filter, told sensors of 1 cm, drives within a millimetre of it.
  EXPECT_NEAR(r.rows[6].result.average.avg_cte, r.rows[5].result.average.avg_cte, 1e-3);
  // Under 0.2 s dead time the compensated MPC completes what the plain one does not.
  EXPECT_LT(CompletedTracks(r.rows[n + 3].result), CompletedTracks(r.rows[n + 4].result));
}

TEST(Robustness, WritesTablesAndFigures) {
  const std::string dir = ::testing::TempDir() + "/robustness_" + std::to_string(::getpid());
  const RobustnessResult r =
      RunRobustness(Config{}, TwoConditions(), DefaultEntrants({}), TwoTracks(), 2, nullptr);
  WriteRobustness(r, dir);
  for (const char* f : {"robustness.csv", "robustness.json", "robustness.md",
                        "figures/robustness_action_delay_completion.svg", "figures/robustness_action_delay_cte.svg"})
    EXPECT_TRUE(FileExists(dir + "/" + f)) << f;
  EXPECT_NE(ReadFile(dir + "/robustness.md").find("| delay 0.2 s |"), std::string::npos);
}

TEST(Robustness, DefaultGridHasTheNamedConditions) {
  std::vector<std::string> names;
  for (const Condition& c : DefaultConditions()) {
    names.push_back(c.name);
    EXPECT_NO_THROW(ApplyCondition(Config{}, c)) << c.name;
  }
  for (const char* want : {"nominal", "delay 0.1 s", "realistic", "autoware", "wheelbase x1.2", "pose noise 0.2 m"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
}

TEST(Robustness, ShippedConditionFilesLoad) {
  const std::string dir = std::string(PATHFOLLOW_SOURCE_DIR) + "/configs/conditions";
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".toml") continue;
    ++files;
    for (const Condition& c : LoadConditions(entry.path().string()))
      EXPECT_NO_THROW(ApplyCondition(Config{}, c)) << entry.path() << ": " << c.name;
  }
  EXPECT_GE(files, 2);
  // The mismatch group: eight true cars, every controller told the same
  // nominal actuator (Autoware's) whatever the true car is.
  const std::vector<Condition> mismatch = LoadConditions(dir + "/mismatch.toml");
  ASSERT_EQ(mismatch.size(), 8u);
  for (const Condition& c : mismatch) {
    const Config told = ApplyCondition(Config{}, c);
    EXPECT_EQ(c.group, "mismatch");
    EXPECT_EQ(told.stanley.delay_compensation, 0.2) << c.name;
    EXPECT_EQ(told.policy.delay_compensation, 0.2) << c.name;
    EXPECT_EQ(told.mpc.delay_compensation, 0.2) << c.name;
    EXPECT_EQ(told.mpc.steer_lag, 0.27) << c.name;
    EXPECT_EQ(told.mpc.accel_lag, 0.1) << c.name;
  }
  EXPECT_EQ(ApplyCondition(Config{}, mismatch[3]).perturb.action_delay, 0.3);
  EXPECT_EQ(ApplyCondition(Config{}, mismatch[3]).perturb.steer_lag, 0.4);
}

TEST(Robustness, ConditionsFileErrorsNameFileAndLine) {
  const std::string file = ::testing::TempDir() + "/conditions_" + std::to_string(::getpid()) + ".toml";
  auto write = [&](const std::string& text) { std::ofstream(file) << text; };
  write("[[condition]]\nname = \"d\"\ngroup = \"action_delay\"\nmagnitude = 0.1\nset = [\"perturb.action_delay=0.1\"]\n");
  const std::vector<Condition> ok = LoadConditions(file);
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_EQ(ok[0].overrides, std::vector<std::string>{"perturb.action_delay=0.1"});
  write("[[condition]]\nname = \"d\"\nmagnitud = 0.1\n");
  try {
    LoadConditions(file);
    FAIL() << "a misspelt key must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file + ":3"), std::string::npos) << e.what();
  }
  for (const auto& [text, message] : {std::pair{"[[condition]]\nname = \"d\"\n\nmagnitude = \"big\"\n",
                                                 ":4: condition.magnitude expects a number, got a string"},
                                       {"[[condition]]\nname = \"d\"\nset = [\"a=1\", 2]\n",
                                        ":3: condition.set entry expects a string, got an integer"}}) {
    write(text);
    try {
      LoadConditions(file);
      ADD_FAILURE() << text;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), file + message);
    }
  }
  write("[[condition]]\nname = \"d\"\nset = [\"perturb.action_delay=0.05\"]\n");
  EXPECT_THROW(ApplyCondition(Config{}, LoadConditions(file)[0]), Error);
  std::remove(file.c_str());
}

}  // namespace
}  // namespace pf
