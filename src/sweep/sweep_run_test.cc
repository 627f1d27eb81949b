// The real pathfollow binary under signals and launchers: SIGTERM during
// training checkpoints and resumes bit-identically; a sweep killed midway
// finishes with the files of an uninterrupted one; and a two-task array job
// on a one-node Slurm started here (scripts/local_slurm.sh) gives the same
// runs as the local launcher. See docs/sweeps.md.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "common/run_lock.h"
#include "support/shell_test_support.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string Slurp(const std::string& f) {
  std::ifstream in(f, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Dir(const std::string& name) {
  const std::string d = fs::absolute(::testing::TempDir() + "/sweeprun_" + name).string();
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void WriteText(const std::string& file, const std::string& text) { std::ofstream(file) << text; }

using Outcome = pf::ShellRun;

Outcome Shell(const std::string& cmd) { return pf::RunShell(cmd + " 2>&1"); }

Outcome Pathfollow(const std::string& args) { return Shell(std::string(PATHFOLLOW_CLI) + " " + args); }

// A process in the background (output to log_file), to be signalled.
pid_t Start(const std::string& args, const std::string& log_file) {
  const std::string cmd = "exec " + std::string(PATHFOLLOW_CLI) + " " + args + " > '" + log_file + "' 2>&1";
  const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
  pid_t pid = 0;
  if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) return -1;
  return pid;
}

int Wait(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

// Episode rows in a progress.csv.
int Rows(const std::string& progress_csv) {
  std::ifstream in(progress_csv);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line.empty() ? 0 : 1;
  return n > 0 ? n - 1 : 0;
}

// Waits until pred() holds or the process has ended or the time is up.
template <typename Pred>
bool WaitFor(Pred pred, pid_t pid, double seconds) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    if (pred()) return true;
    if (pid > 0 && waitpid(pid, nullptr, WNOHANG) == pid) return false;  // ended (and reaped) first
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// progress.csv without its wall-time columns (the last two: wall_s and
// steps_per_s): what must be identical between an interrupted and an
// uninterrupted run.
std::string ProgressWithoutWallTime(const std::string& file) {
  std::istringstream in(Slurp(file));
  std::string out;
  for (std::string line; std::getline(in, line);) {
    line = line.substr(0, line.rfind(','));
    out += line.substr(0, line.rfind(',')) + "\n";
  }
  return out;
}

// results.json without what names the run's own folder: the command line and
// the policy file's path in its provenance (the policy's hash stays).
std::string ResultsWithoutPaths(const std::string& file) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(Slurp(file));
  if (j.contains("provenance")) {
    j["provenance"].erase("command");
    if (j["provenance"].contains("policy")) j["provenance"]["policy"].erase("file");
  }
  return j.dump(1);
}

// The files of a finished run that must be bit-identical whichever way it
// was run.
void ExpectSameRun(const std::string& a, const std::string& b, bool with_eval_last) {
  for (const char* f : {"policy.safetensors", "policy_last.safetensors", "policy_best.safetensors", "config.toml",
                        "validation.csv", "eval/track_01.csv"}) {
    ASSERT_TRUE(fs::exists(a + "/" + f)) << a << "/" << f;
    EXPECT_EQ(Slurp(a + "/" + f), Slurp(b + "/" + f)) << f << " differs between " << a << " and " << b;
  }
  EXPECT_EQ(ResultsWithoutPaths(a + "/eval/results.json"), ResultsWithoutPaths(b + "/eval/results.json"));
  if (with_eval_last) {
    EXPECT_EQ(ResultsWithoutPaths(a + "/eval_last/results.json"), ResultsWithoutPaths(b + "/eval_last/results.json"));
  }
  EXPECT_EQ(ProgressWithoutWallTime(a + "/progress.csv"), ProgressWithoutWallTime(b + "/progress.csv"));
}

// A training of some seconds that checkpoints after every episode, so a
// signal lands mid-run with episodes already on disk.
const char* kSignalConfig =
    "[train]\nepochs = 2\nepisodes_per_epoch = 40\ninitial_explore_episodes = 4\nvalidate_every = 20\n"
    "validation_tracks = 2\ncheckpoint_every = 4\n[ddpg]\nlearning_starts = 64\nreplay_capacity = 2000\n"
    "[eval]\ntracks = 2\n";

// The tiny training of the Slurm test: a second or so per run.
const char* kTinyConfig =
    "[train]\nepochs = 2\nepisodes_per_epoch = 12\ninitial_explore_episodes = 2\nvalidate_every = 4\n"
    "validation_tracks = 2\n[ddpg]\nlearning_starts = 64\nreplay_capacity = 2000\n"
    "[eval]\ntracks = 2\n";

TEST(Sigterm, TrainingCheckpointsAndTheResumedRunIsBitIdentical) {
  const std::string d = Dir("sigterm");
  WriteText(d + "/small.toml", kSignalConfig);
  ASSERT_EQ(Pathfollow("train --quiet --out " + d + "/whole --config " + d + "/small.toml").status, 0);

  const pid_t pid = Start("train --quiet --out " + d + "/cut --config " + d + "/small.toml", d + "/cut.log");
  ASSERT_GT(pid, 0);
  const bool mid_run = WaitFor([&] { return Rows(d + "/cut/progress.csv") >= 8; }, pid, 60);
  ASSERT_TRUE(mid_run) << "the training ended before it could be interrupted: " << Slurp(d + "/cut.log");
  kill(pid, SIGTERM);
  EXPECT_EQ(Wait(pid), 130) << Slurp(d + "/cut.log");
  EXPECT_NE(Slurp(d + "/cut.log").find("checkpoint saved"), std::string::npos) << Slurp(d + "/cut.log");
  EXPECT_TRUE(fs::exists(d + "/cut/checkpoint.safetensors"));
  EXPECT_FALSE(fs::exists(d + "/cut/policy.safetensors"));  // not finished
  const int cut_at = Rows(d + "/cut/progress.csv");
  EXPECT_LT(cut_at, 80);

  const Outcome resumed = Pathfollow("train --quiet --resume " + d + "/cut");
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  ExpectSameRun(d + "/whole", d + "/cut", false);
}

TEST(SweepResume, AKilledSweepFinishesWithTheResultsOfAnUninterruptedOne) {
  const std::string d = Dir("resume");
  WriteText(d + "/tiny.toml", kSignalConfig);
  WriteText(d + "/sweep.toml",
            "base_config = \"tiny.toml\"\nseeds = [1, 2]\n[[setting]]\nname = \"default\"\n"
            "[[setting]]\nname = \"no_uniform\"\nset = [\"train.initial_explore_episodes=0\"]\n[run]\neval_last = true\n");
  const Outcome whole = Pathfollow("sweep " + d + "/sweep.toml --out " + d + "/whole --jobs 2");
  ASSERT_EQ(whole.status, 0) << whole.out;
  EXPECT_NE(whole.out.find("4/4 runs done"), std::string::npos) << whole.out;

  // Stopped while the first runs are halfway, then run again.
  const pid_t pid = Start("sweep " + d + "/sweep.toml --out " + d + "/cut --jobs 2", d + "/cut.log");
  ASSERT_GT(pid, 0);
  const bool mid_run = WaitFor([&] { return Rows(d + "/cut/default_s1/progress.csv") >= 20; }, pid, 60);
  ASSERT_TRUE(mid_run) << Slurp(d + "/cut.log");
  kill(pid, SIGTERM);
  EXPECT_EQ(Wait(pid), 130) << Slurp(d + "/cut.log");
  const Outcome status = Pathfollow("sweep status " + d + "/cut");
  EXPECT_EQ(status.status, 0);
  EXPECT_NE(status.out.find("| default_s1 | default | 1 | interrupted |"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("0 of 4 runs done"), std::string::npos) << status.out;

  const Outcome again = Pathfollow("sweep " + d + "/sweep.toml --out " + d + "/cut --jobs 1");
  ASSERT_EQ(again.status, 0) << again.out;
  for (const char* run : {"default_s1", "default_s2", "no_uniform_s1", "no_uniform_s2"})
    ExpectSameRun(d + "/whole/" + run, d + "/cut/" + run, true);
  EXPECT_NE(Slurp(d + "/cut/_sweep/logs/default_s1.log").find("train --quiet --resume"), std::string::npos);

  // A third time: nothing left to do.
  const Outcome third = Pathfollow("sweep " + d + "/sweep.toml --out " + d + "/cut");
  EXPECT_EQ(third.status, 0);
  EXPECT_NE(third.out.find("4/4 runs done, 0 running"), std::string::npos) << third.out;

  // The summaries of the two folders agree (they name the same runs).
  ASSERT_EQ(Pathfollow("summarize " + d + "/whole").status, 0);
  ASSERT_EQ(Pathfollow("summarize " + d + "/cut").status, 0);
  EXPECT_NE(Slurp(d + "/whole/summary/summary.json").find("\"iqm_ci\""), std::string::npos);
  EXPECT_NE(Slurp(d + "/cut/summary/summary.md").find("## no_uniform (2 runs)"), std::string::npos);
}

TEST(SweepCli, BadInputIsOneLineAndNothingRuns) {
  const std::string d = Dir("cli");
  WriteText(d + "/s.toml", "seeds = [1]\nset = [\"ddpg.gama=0.9\"]\n");
  Outcome r = Pathfollow("sweep " + d + "/s.toml --out " + d + "/out");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("unknown key 'ddpg.gama'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d + "/out"));
  WriteText(d + "/s.toml", "seeds = [1]\n");
  EXPECT_EQ(Pathfollow("sweep " + d + "/s.toml").status, 2);  // no --out
  EXPECT_EQ(Pathfollow("sweep " + d + "/s.toml --out " + d + "/out --launcher pbs").status, 2);
  r = Pathfollow("sweep " + d + "/s.toml --out " + d + "/out --runs default_s9");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("no run named 'default_s9'"), std::string::npos) << r.out;
  r = Pathfollow("sweep " + d + "/s.toml --out " + d + "/out --dry-run");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("default_s1: --set train.seed=1"), std::string::npos) << r.out;
  r = Pathfollow("sweep status " + d + "/nothing");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("not a sweep folder"), std::string::npos) << r.out;
  r = Pathfollow("sweep " + d + "/s.toml --out " + d + "/out --launcher slurm --dry-run --time 00:02:00");
  EXPECT_EQ(r.status, 2);  // the default warning of 300 s does not fit into 2 minutes
  EXPECT_NE(r.out.find("signal_seconds"), std::string::npos) << r.out;
  r = Pathfollow("sweep " + d + "/s.toml --out " + d + "/out --launcher slurm --dry-run --time 00:20:00");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(Slurp(d + "/out/_sweep/slurm/array.sh").find("#SBATCH --time=00:20:00"), std::string::npos);
  r = Pathfollow("sweep task " + d + "/out --index 5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("the sweep has 1 runs"), std::string::npos) << r.out;
}

// One launcher per sweep folder from before its plan is written: a second
// one (here: a Slurm submission while the folder is held) stops at once and
// writes nothing, so it can never launch the other sweep's configs.
TEST(SweepCli, ASecondLauncherOnTheSameFolderStopsBeforeWritingItsPlan) {
  const std::string d = Dir("two_launchers");
  WriteText(d + "/s.toml", "seeds = [1]\n");
  fs::create_directories(d + "/out/_sweep");
  {
    const pf::RunLock held(d + "/out/_sweep");
    const Outcome r = Pathfollow("sweep " + d + "/s.toml --out " + d + "/out --launcher slurm --dry-run");
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("is in use by process"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(d + "/out/_sweep/plan.json"));
  }
  EXPECT_EQ(Pathfollow("sweep " + d + "/s.toml --out " + d + "/out --launcher slurm --dry-run").status, 0);
  EXPECT_TRUE(fs::exists(d + "/out/_sweep/plan.json"));
  // A folder Slurm cannot take is refused before anything is written.
  const Outcome r = Pathfollow("sweep " + d + "/s.toml --out '" + d + "/a b' --launcher slurm --dry-run");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("has a space"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d + "/a b"));
}

// ---- a real Slurm ----

// Why this machine cannot run the Slurm test ("" if it can).
std::string SlurmUnavailable() {
  for (const char* tool : {"munged", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "sinfo"})
    if (Shell(std::string("command -v ") + tool).status != 0)
      return std::string(tool) + " is not installed (Debian packages slurm-wlm and munge; scripts/install_deps.sh)";
  if (geteuid() != 0) return "slurmd must run as root to start jobs; run the tests as root";
  return "";
}

// Starts scripts/local_slurm.sh in a folder and stops it when destroyed,
// also when an assertion ends the test early.
class LocalSlurm {
 public:
  explicit LocalSlurm(const std::string& dir) : dir_(dir) {
    const Outcome r = Shell(Script() + " start '" + dir_ + "'");
    started_ = r.status == 0;
    start_output_ = r.out;
    if (started_) setenv("SLURM_CONF", (dir_ + "/slurm.conf").c_str(), 1);
  }
  ~LocalSlurm() {
    Shell(Script() + " stop '" + dir_ + "'");
    unsetenv("SLURM_CONF");
  }
  bool started() const { return started_; }
  const std::string& start_output() const { return start_output_; }

 private:
  static std::string Script() { return std::string(PATHFOLLOW_SOURCE_DIR) + "/scripts/local_slurm.sh"; }
  std::string dir_;
  bool started_ = false;
  std::string start_output_;
};

TEST(Slurm, ATwoTaskArrayJobOnALocalClusterGivesTheLocalLaunchersRuns) {
  if (const std::string why = SlurmUnavailable(); !why.empty()) GTEST_SKIP() << "no Slurm here: " << why;
  const std::string d = Dir("slurm");
  WriteText(d + "/tiny.toml", kTinyConfig);
  WriteText(d + "/sweep.toml",
            "name = \"tiny\"\nbase_config = \"tiny.toml\"\nseeds = [1, 2]\n[run]\neval_last = true\n"
            "[slurm]\ntime = \"00:05:00\"\nsignal_seconds = 60\n");
  const LocalSlurm slurm(d + "/cluster");
  ASSERT_TRUE(slurm.started()) << slurm.start_output();

  const Outcome submit = Pathfollow("sweep " + d + "/sweep.toml --out " + d + "/slurm --launcher slurm");
  ASSERT_EQ(submit.status, 0) << submit.out;
  EXPECT_NE(submit.out.find("submitted"), std::string::npos) << submit.out;
  // The same command again while the array is queued or running starts nothing twice.
  const Outcome again = Pathfollow("sweep " + d + "/sweep.toml --out " + d + "/slurm --launcher slurm");
  EXPECT_NE(again.status, 0) << again.out;
  EXPECT_NE(again.out.find("still has this sweep's job(s) 1_"), std::string::npos) << again.out;
  const bool done = WaitFor(
      [&] { return Pathfollow("sweep status " + d + "/slurm").out.find("2 of 2 runs done") != std::string::npos; }, -1,
      90);
  const Outcome status = Pathfollow("sweep status " + d + "/slurm");
  ASSERT_TRUE(done) << status.out << Shell("cat " + d + "/slurm/_sweep/logs/*").out;
  EXPECT_NE(status.out.find("| Slurm |"), std::string::npos) << status.out;
  const Outcome finished = Pathfollow("sweep " + d + "/sweep.toml --out " + d + "/slurm --launcher slurm");
  EXPECT_EQ(finished.status, 0) << finished.out;
  EXPECT_NE(finished.out.find("nothing submitted"), std::string::npos) << finished.out;

  // Both run folders are complete, and equal to the local launcher's.
  const Outcome local = Pathfollow("sweep " + d + "/sweep.toml --out " + d + "/local --jobs 2");
  ASSERT_EQ(local.status, 0) << local.out;
  for (const char* run : {"default_s1", "default_s2"}) ExpectSameRun(d + "/local/" + run, d + "/slurm/" + run, true);
  EXPECT_TRUE(fs::exists(d + "/slurm/_sweep/logs/slurm-1_0.out") || fs::exists(d + "/slurm/_sweep/logs/slurm-1_1.out"));

  const Outcome summary = Pathfollow("summarize " + d + "/slurm");
  ASSERT_EQ(summary.status, 0) << summary.out;
  EXPECT_NE(summary.out.find("## default (2 runs)"), std::string::npos) << summary.out;
  EXPECT_NE(summary.out.find("| default_s1 |"), std::string::npos) << summary.out;
  EXPECT_NE(summary.out.find("95 % CI of the mean"), std::string::npos) << summary.out;
  for (const char* f : {"summary.md", "summary.json", "curve_completion.svg", "curve_reward.svg"})
    EXPECT_TRUE(fs::exists(d + "/slurm/summary/" + f)) << f;
}

}  // namespace
