// Sweep files, their expansion into runs, the plan on disk and the Slurm
// array script (sweep/plan.h, sweep/launch.h, docs/sweeps.md).
#include "sweep/run_state.h"

#include <chrono>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "support/error_of.h"

#include "common/error.h"
#include "common/io.h"
#include "config/config.h"
#include "sweep/launch.h"

namespace pf {
namespace {

using pf::test::ErrorOf;

namespace fs = std::filesystem;

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/sweep_" + name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string f = dir + "/" + name;
  std::ofstream(f) << text;
  return f;
}

// The message of the pf::Error that f throws ("" if none).
TEST(SweepExpansion, SeedsOnlyGiveTheDefaultSettingInSeedOrder) {
  const std::string d = Dir("seeds");
  const SweepPlan plan = ExpandSweep(LoadSweepFile(Write(d, "study.toml", "seeds = [3, 1, 2]\n")));
  EXPECT_EQ(plan.name, "study");
  ASSERT_EQ(plan.runs.size(), 3u);
  EXPECT_EQ(plan.settings, std::vector<std::string>{"default"});
  EXPECT_EQ(plan.runs[0].name, "default_s3");
  EXPECT_EQ(plan.runs[1].name, "default_s1");
  EXPECT_EQ(plan.runs[0].overrides, std::vector<std::string>{"train.seed=3"});
  // Each run's config is what `pathfollow train --set train.seed=S` resolves.
  EXPECT_EQ(plan.runs[1].config_toml, ConfigToToml(ResolveConfig("", {"train.seed=1"})));
  EXPECT_EQ(plan.runs[0].total_episodes, Config().train.epochs * Config().train.episodes_per_epoch);
}

TEST(SweepExpansion, SettingsTimesGridTimesSeedsWithCommonOverridesFirst) {
  const std::string d = Dir("grid");
  Write(d, "base.toml", "[train]\nepochs = 3\n");
  const std::string f = Write(d, "g.toml",
                              "name = \"g\"\nbase_config = \"base.toml\"\nset = [\"train.episodes_per_epoch=7\"]\n"
                              "seeds = [1, 2]\n"
                              "[[setting]]\nname = \"a\"\n"
                              "[[setting]]\nname = \"b\"\nset = [\"train.initial_explore_episodes=0\"]\n"
                              "[grid]\n\"ddpg.gamma\" = [0.98, 0.99]\n\"train.select_policy\" = [\"last\"]\n");
  const SweepPlan plan = ExpandSweep(LoadSweepFile(f));
  ASSERT_EQ(plan.runs.size(), 2u * 2u * 2u);
  EXPECT_EQ(plan.settings, (std::vector<std::string>{"a-gamma=0.98-select_policy=last", "a-gamma=0.99-select_policy=last",
                                                      "b-gamma=0.98-select_policy=last", "b-gamma=0.99-select_policy=last"}));
  const SweepRun& r = plan.runs[5];  // b, gamma 0.98, seed 2
  EXPECT_EQ(r.name, "b-gamma=0.98-select_policy=last_s2");
  EXPECT_EQ(r.setting, "b-gamma=0.98-select_policy=last");
  EXPECT_EQ(r.seed, 2u);
  EXPECT_EQ(r.overrides, (std::vector<std::string>{"train.episodes_per_epoch=7", "train.initial_explore_episodes=0",
                                                   "ddpg.gamma=0.98", "train.select_policy=last", "train.seed=2"}));
  EXPECT_EQ(r.config_toml, ConfigToToml(ResolveConfig(d + "/base.toml", r.overrides)));
  EXPECT_EQ(r.total_episodes, 3 * 7);
}

TEST(SweepExpansion, AGridAloneNamesSettingsByItsValues) {
  const std::string d = Dir("gridonly");
  const SweepPlan plan = ExpandSweep(
      LoadSweepFile(Write(d, "s.toml", "seeds = [1]\n[grid]\n\"ddpg.tau\" = [0.001, 0.005]\n")));
  ASSERT_EQ(plan.runs.size(), 2u);
  EXPECT_EQ(plan.runs[0].name, "tau=0.001_s1");
  EXPECT_EQ(plan.runs[1].name, "tau=0.005_s1");
}

TEST(SweepExpansion, BadSweepFilesNameFileLineAndKey) {
  const std::string d = Dir("bad");
  auto error = [&](const std::string& text) {
    return ErrorOf([&] { ExpandSweep(LoadSweepFile(Write(d, "bad.toml", text))); });
  };
  EXPECT_NE(error("").find("no seeds"), std::string::npos);
  EXPECT_NE(error("seeds = [1]\nsede = 2\n").find("bad.toml:2: unknown key 'sede'"), std::string::npos);
  EXPECT_NE(error("seeds = [1, 1]\n").find("listed twice"), std::string::npos);
  EXPECT_NE(error("seeds = [-1]\n").find("bad.toml:1: seeds entry must be >= 0"), std::string::npos);
  EXPECT_NE(error("seeds = [2,\n 1000000]\n").find("bad.toml:2: seeds entry = 1000000: must be < 1000000 (a train.seed)"),
            std::string::npos);
  EXPECT_NE(error("seeds = [1]\nname = 3\n").find("bad.toml:2: name expects a string, got an integer"), std::string::npos);
  EXPECT_NE(error("seeds = [1]\n[run]\nvalidation_tracks = 10001\n").find("bad.toml:3: run.validation_tracks = 10001: must be in [0, 10000]"),
            std::string::npos);
  EXPECT_NE(error("seeds = [1]\n[slurm]\ncpus_per_task = 99999999999\n").find("bad.toml:3: slurm.cpus_per_task = 99999999999 is out of range"),
            std::string::npos);
  EXPECT_NE(error("seeds = [1]\n[[setting]]\nname = \"a/b\"\n").find("it names folders"), std::string::npos);
  EXPECT_NE(error("seeds = [1]\n[[setting]]\nname = \"a\"\n[[setting]]\nname = \"a\"\n").find("defined twice"),
            std::string::npos);
  EXPECT_NE(error("seeds = [1]\nset = [\"ddpg.gama=1\"]\n").find("unknown key 'ddpg.gama'"), std::string::npos);
  EXPECT_NE(error("seeds = [1]\nset = [\"train.epochs=0\"]\n").find("seed 1"), std::string::npos);
  EXPECT_NE(error("seeds = [1]\n[run]\nevals = true\n").find("bad.toml:3: unknown key 'run.evals'"), std::string::npos);
  EXPECT_NE(error("seeds = [1]\n[slurm]\ntime = \"soon\"\n").find("is not a time limit"), std::string::npos);
  EXPECT_NE(error("seeds = [1]\n[slurm]\ntime = \"5\"\n").find("less than the time limit"), std::string::npos);
  EXPECT_NE(error("seeds = [1]\n[slurm]\nextra = [\"--x=$(rm)\"]\n").find("not an sbatch option"), std::string::npos);
  EXPECT_NE(error("seeds = [1]\nbase_config = \"missing.toml\"\n").find("does not exist"), std::string::npos);
  EXPECT_NE(error("seeds = [1\n").find("bad.toml:"), std::string::npos);
  EXPECT_NE(error("seeds = [1]\n[grid]\n\"ddpg.tau\" = []\n").find("non-empty"), std::string::npos);
}

TEST(SweepPlanFiles, WrittenOnceThenTheSamePlanIsAcceptedAndAnotherRefused) {
  const std::string d = Dir("plan");
  const std::string f = Write(d, "s.toml", "seeds = [1, 2]\n[run]\neval_last = true\n[slurm]\ntime = \"00:30:00\"\n");
  const SweepPlan plan = ExpandSweep(LoadSweepFile(f));
  const std::string out = d + "/out";
  EXPECT_FALSE(IsSweepFolder(out));
  WritePlan(plan, ReadFile(f), out);
  EXPECT_TRUE(IsSweepFolder(out));
  const SweepPlan back = LoadPlan(out);
  ASSERT_EQ(back.runs.size(), 2u);
  EXPECT_EQ(back.runs[1].name, "default_s2");
  EXPECT_EQ(back.runs[1].config_toml, plan.runs[1].config_toml);
  EXPECT_TRUE(back.steps.eval_last);
  EXPECT_EQ(back.slurm.time, "00:30:00");
  EXPECT_NO_THROW(WritePlan(plan, ReadFile(f), out));
  // Another time limit is the same sweep (resubmitted with more time).
  SweepPlan longer = plan;
  longer.slurm.time = "01:00:00";
  EXPECT_NO_THROW(WritePlan(longer, "", out));
  EXPECT_EQ(LoadPlan(out).slurm.time, "01:00:00");
  // Other runs or another config are not.
  const SweepPlan more = ExpandSweep(LoadSweepFile(Write(d, "t.toml", "seeds = [1, 2, 3]\n[run]\neval_last = true\n")));
  EXPECT_NE(ErrorOf([&] { WritePlan(more, "", out); }).find("holds another sweep"), std::string::npos);
  const SweepPlan other = ExpandSweep(
      LoadSweepFile(Write(d, "u.toml", "seeds = [1, 2]\nset = [\"ddpg.gamma=0.9\"]\n[run]\neval_last = true\n")));
  EXPECT_NE(ErrorOf([&] { WritePlan(other, "", out); }).find("holds another sweep"), std::string::npos);
  // The same overrides over a base config that has changed since.
  Write(d, "base.toml", "[train]\nepochs = 3\n");
  const std::string based = Write(d, "v.toml", "base_config = \"base.toml\"\nseeds = [1]\n");
  WritePlan(ExpandSweep(LoadSweepFile(based)), "", d + "/based");
  Write(d, "base.toml", "[train]\nepochs = 3\n[ddpg]\ngamma = 0.9\n");
  EXPECT_NE(ErrorOf([&] { WritePlan(ExpandSweep(LoadSweepFile(based)), "", d + "/based"); }).find("another config"),
            std::string::npos);
  // A plan saved by an earlier version holds the same configs in other words
  // (the learners' settings under [ddpg], no train.tensorboard): the same sweep.
  {
    for (const SweepRun& r : plan.runs) {
      const std::string file = out + "/_sweep/configs/" + r.name + ".toml";
      std::string text = ReadFile(file);
      const std::size_t at = text.find("[learner]");
      ASSERT_NE(at, std::string::npos);
      text.replace(at, 9, "[ddpg]");
      const std::size_t tb = text.find("tensorboard = false\n");
      ASSERT_NE(tb, std::string::npos);
      text.erase(tb, std::string("tensorboard = false\n").size());
      WriteFileAtomic(file, text);
    }
    EXPECT_EQ(ErrorOf([&] { WritePlan(plan, "", out); }), "(no error)");
    EXPECT_NE(ErrorOf([&] { WritePlan(other, "", out); }).find("holds another sweep"), std::string::npos);
  }
  EXPECT_NE(ErrorOf([&] { LoadPlan(d); }).find("not a sweep folder"), std::string::npos);
  Write(out + "/_sweep", "plan.json", "{\"name\": 1}");
  EXPECT_NE(ErrorOf([&] { LoadPlan(out); }).find("not a sweep plan"), std::string::npos);
}

TEST(SweepPlanFiles, RunStateFromTheFolderAndTheMarkers) {
  const std::string d = Dir("state");
  const std::string f = Write(d, "s.toml", "seeds = [1]\n");
  const SweepPlan plan = ExpandSweep(LoadSweepFile(f));
  WritePlan(plan, ReadFile(f), d + "/out");
  const SweepRun& run = plan.runs[0];
  EXPECT_EQ(InspectRun(d + "/out", run).state, RunState::kNotStarted);
  fs::create_directories(d + "/out/default_s1");
  Write(d + "/out/default_s1", "checkpoint.safetensors", "x");
  Write(d + "/out/default_s1", "progress.csv", "episode,x\n0,1\n1,2\n\n");
  EXPECT_EQ(InspectRun(d + "/out", run).state, RunState::kInterrupted);
  EXPECT_EQ(InspectRun(d + "/out", run).episodes_done, 2);
  {
    const RunTaskLock lock(d + "/out", run);
    EXPECT_EQ(InspectRun(d + "/out", run).state, RunState::kRunning);
    EXPECT_THROW(RunTaskLock(d + "/out", run), Error);
  }
  MarkRunFailed(d + "/out", run, "train exited with status 1");
  EXPECT_EQ(InspectRun(d + "/out", run).state, RunState::kFailed);
  EXPECT_EQ(InspectRun(d + "/out", run).failure, "train exited with status 1");
  MarkRunDone(d + "/out", run);
  EXPECT_EQ(InspectRun(d + "/out", run).state, RunState::kDone);
}

TEST(SlurmScript, OneArrayTaskPerUnfinishedRunWithTheSweepsLimits) {
  const std::string d = Dir("slurm");
  const std::string f = Write(d, "s.toml",
                              "name = \"study\"\nseeds = [1, 2, 3]\n[slurm]\ntime = \"00:20:00\"\npartition = \"cpu\"\n"
                              "max_parallel = 2\nsignal_seconds = 120\nextra = [\"--account=proj\"]\n");
  const SweepPlan plan = ExpandSweep(LoadSweepFile(f));
  const std::string script = SlurmArrayScript(d + "/out", plan, {0, 2}, "/opt/pf/pathfollow");
  for (const char* line : {"#SBATCH --array=0,2%2\n", "#SBATCH --time=00:20:00\n", "#SBATCH --partition=cpu\n",
                           "#SBATCH --cpus-per-task=1\n", "#SBATCH --signal=B:USR1@120\n",
                           "#SBATCH --account=proj\n", "#SBATCH --requeue\n", "#SBATCH --job-name=pf-study\n",
                           "exe='/opt/pf/pathfollow'\n", "sweep task \"$dir\" --index \"$SLURM_ARRAY_TASK_ID\"",
                           "scontrol requeue"})
    EXPECT_NE(script.find(line), std::string::npos) << line;
  EXPECT_NE(script.find("#SBATCH --output=" + fs::absolute(d + "/out").lexically_normal().string() +
                        "/_sweep/logs/slurm-%A_%a.out"),
            std::string::npos);
  // A dry run writes the script for every unfinished run and submits nothing.
  WritePlan(plan, ReadFile(f), d + "/out");
  MarkRunDone(d + "/out", plan.runs[1]);
  std::string job = "unset";
  const std::string file = SubmitSlurmSweep(d + "/out", plan, "/opt/pf/pathfollow", true, &job);
  EXPECT_EQ(job, "");
  EXPECT_NE(ReadFile(file).find("#SBATCH --array=0,2%2\n"), std::string::npos);
}

// Nothing from the user reaches the generated script unchecked: a folder
// sbatch would split (space), expand (%) or read as a new line is refused,
// in a dry run too.
TEST(SlurmScript, AFolderSlurmCannotTakeIsRefusedNotWritten) {
  const std::string d = Dir("slurm_names");
  const SweepPlan plan = ExpandSweep(LoadSweepFile(Write(d, "s.toml", "seeds = [1]\n")));
  for (const std::string& bad : {std::string("/line\ntouch /tmp/pf_owned"), std::string("/a%jb"),
                                 std::string("/with space"), std::string("/quote'x"), std::string("/dollar$x")}) {
    const std::string err = ErrorOf([&] { SlurmArrayScript(d + bad, plan, {0}, "/opt/pf/pathfollow"); });
    EXPECT_NE(err.find("Slurm needs a folder of letters, digits"), std::string::npos) << bad;
    EXPECT_EQ(err.find('\n'), std::string::npos) << "one line: " << err;
  }
  const std::string dir = d + "/a%b";
  std::string job;
  EXPECT_NE(ErrorOf([&] { SubmitSlurmSweep(dir, plan, "/opt/pf/pathfollow", true, &job); }).find("'%'"),
            std::string::npos);
  EXPECT_FALSE(FileExists(dir + "/_sweep/slurm/array.sh"));
  EXPECT_EQ(ErrorOf([&] { SlurmArrayScript(d + "/ok-name_1.2+x=y@z", plan, {0}, "/opt/pf/pathfollow"); }), "(no error)");
  // Slurm keeps the time limit in 32-bit minutes: 2^32 minutes would wrap.
  SlurmOptions s;
  s.time = "4294967296";
  EXPECT_NE(s.Validate().find("more than 365 days"), std::string::npos);
  s.time = "365-00:00:00";
  EXPECT_EQ(s.Validate(), "");
}

TEST(SweepExpansion, TheSeedsAreTheOnlySourceOfTrainSeed) {
  const std::string d = Dir("seed_twice");
  for (const char* text : {"seeds = [1]\n[grid]\n\"train.seed\" = [5, 6]\n", "seeds = [1]\nset = [\"train.seed=5\"]\n",
                           "seeds = [1]\n[[setting]]\nname = \"a\"\nset = [\"train.seed=5\"]\n"})
    EXPECT_NE(ErrorOf([&] { ExpandSweep(LoadSweepFile(Write(d, "s.toml", text))); }).find("set by seeds"),
              std::string::npos)
        << text;
}

TEST(SweepExpansion, AGridOfAMillionRunsIsRefusedAtOnce) {
  const std::string d = Dir("huge");
  std::string values;
  for (int i = 0; i < 1000; ++i) values += (i ? ", " : "") + std::to_string(i + 1);
  const std::string f = Write(d, "s.toml", "seeds = [1]\n[grid]\n\"train.epochs\" = [" + values +
                                               "]\n\"train.episodes_per_epoch\" = [" + values + "]\n");
  const auto start = std::chrono::steady_clock::now();
  EXPECT_NE(ErrorOf([&] { ExpandSweep(LoadSweepFile(f)); }).find("more than 10000 runs"), std::string::npos);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
}

TEST(SweepExpansion, AMissingConditionsFileIsReportedWhenTheSweepFileIsRead) {
  const std::string d = Dir("conditions");
  const std::string f =
      Write(d, "s.toml", "seeds = [1]\n[run]\nrobustness = true\nrobustness_conditions = \"missing.toml\"\n");
  const std::string err = ErrorOf([&] { LoadSweepFile(f); });
  EXPECT_NE(err.find(f + ":4: run.robustness_conditions: "), std::string::npos) << err;
  EXPECT_NE(err.find("missing.toml does not exist"), std::string::npos) << err;
  Write(d, "bad.toml", "[[condition]]\nname = 1\n");
  const std::string bad =
      Write(d, "t.toml", "seeds = [1]\n[run]\nrobustness = true\nrobustness_conditions = \"bad.toml\"\n");
  EXPECT_NE(ErrorOf([&] { LoadSweepFile(bad); }).find("bad.toml:2"), std::string::npos);
}

// A new plan does not adopt a run folder that is already there (another
// training's checkpoint would be resumed, or its results taken as the run's).
TEST(SweepPlanFiles, ANewPlanRefusesARunFolderThatIsAlreadyThere) {
  const std::string d = Dir("adopt");
  const std::string f = Write(d, "s.toml", "seeds = [1]\n");
  const SweepPlan plan = ExpandSweep(LoadSweepFile(f));
  fs::create_directories(d + "/out/default_s1");
  Write(d + "/out/default_s1", "checkpoint.safetensors", "another training");
  EXPECT_NE(ErrorOf([&] { WritePlan(plan, ReadFile(f), d + "/out"); }).find("default_s1 already exists"),
            std::string::npos);
  EXPECT_FALSE(IsSweepFolder(d + "/out"));
}

}  // namespace
}  // namespace pf
