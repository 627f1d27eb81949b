// Sweeps: a study of several settings x several seeds, described by one TOML
// file and expanded into one run folder per (setting, seed), each exactly
// what `pathfollow train --out RUN` makes (docs/sweeps.md).
//
//   sweep file  --LoadSweepFile-->  SweepSpec  --ExpandSweep-->  SweepPlan
//   SweepPlan   --WritePlan-->      DIR/_sweep/{plan.json, sweep.toml, configs/RUN.toml}
//
// The plan is the contract between the launcher that starts a sweep and the
// tasks that run it (local processes or Slurm array tasks): a task reads
// DIR/_sweep/plan.json and the run's resolved config, nothing else. Running
// the same sweep file into the same folder again finds the same plan and
// continues it; a different plan in that folder is an error.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pf {

// A named set of overrides ("section.key=value", as for --set).
struct SweepSetting {
  std::string name;
  std::vector<std::string> overrides;
};

// What each run does after training (train always runs, and evaluates the
// selected policy on the test tracks into RUN/eval/).
struct SweepSteps {
  bool eval_last = false;        // RUN/eval_last/: the last weights on the test tracks
  int validation_tracks = 0;     // > 0: RUN/eval_validation/: the policy on this many validation tracks
  bool robustness = false;       // RUN/robustness/: `pathfollow robustness` with the run's policy
  std::string robustness_conditions;  // conditions file (absolute), empty: the built-in grid

  std::string Validate() const;  // empty if valid
};

// sbatch settings of the array job (`--launcher slurm`).
struct SlurmOptions {
  std::string time = "01:00:00";  // --time per task, [D-]HH:MM:SS or minutes
  std::string partition;          // --partition, empty: the cluster's default
  int cpus_per_task = 1;          // --cpus-per-task (the trainer uses one core)
  std::string mem;                // --mem, empty: the cluster's default
  int max_parallel = 0;           // > 0: at most this many tasks at once (--array=...%N)
  int signal_seconds = 300;       // SIGUSR1 this long before the time limit: checkpoint and requeue
  std::vector<std::string> extra;  // further "#SBATCH" options, e.g. "--account=proj"

  std::string Validate() const;  // empty if valid
};

struct SweepSpec {
  std::string file;                  // the sweep file (for messages)
  std::string name;                  // the study's name (default: the file's stem)
  std::string base_config;           // absolute path of the base config file, empty: defaults
  std::vector<std::string> common;   // overrides applied to every run, before the setting's
  std::vector<SweepSetting> settings;  // [[setting]] tables, in file order
  // [grid]: key -> values; every combination is a setting (crossed with
  // [[setting]] if both are given). Values are already override text.
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  std::vector<std::uint64_t> seeds;  // train.seed of each run
  SweepSteps steps;
  SlurmOptions slurm;
};

struct SweepRun {
  std::string name;       // folder name inside DIR: SETTING_sSEED
  std::string setting;
  std::uint64_t seed = 0;
  std::vector<std::string> overrides;  // common, then the setting's, then train.seed=SEED
  std::string config_toml;             // the resolved config (ConfigToToml)
  int total_episodes = 0;              // train.epochs * train.episodes_per_epoch
};

struct SweepPlan {
  std::string name;
  std::vector<std::string> settings;  // names, in order
  std::vector<SweepRun> runs;         // setting-major, then seeds in order
  SweepSteps steps;
  SlurmOptions slurm;
};

// Reads a sweep file; throws pf::Error "FILE:LINE: ..." on any problem.
SweepSpec LoadSweepFile(const std::string& file);

// Expands and resolves every run's config; an invalid override throws
// pf::Error naming the sweep file and the setting.
SweepPlan ExpandSweep(const SweepSpec& spec);

// Where a sweep keeps its own files inside DIR.
std::string SweepMetaDir(const std::string& dir);
std::string SweepRunDir(const std::string& dir, const SweepRun& run);
std::string SweepLogFile(const std::string& dir, const SweepRun& run);
bool IsSweepFolder(const std::string& dir);

// Writes DIR/_sweep/ (plan.json, the sweep file's copy, configs/RUN.toml).
// If DIR already holds a plan it must be the same one (then nothing is
// rewritten); otherwise pf::Error says which run differs.
void WritePlan(const SweepPlan& plan, const std::string& sweep_file_text, const std::string& dir);

// Reads DIR/_sweep/plan.json and the run configs; throws pf::Error naming the file.
SweepPlan LoadPlan(const std::string& dir);

// The run with this name, or pf::Error listing none.
const SweepRun& FindRun(const SweepPlan& plan, const std::string& name);

// ---- the state of a run, from its folder ----

enum class RunState {
  kNotStarted,   // no checkpoint yet
  kRunning,      // a task holds the run (on this machine)
  kInterrupted,  // a checkpoint, the schedule not finished (or the steps after it)
  kFailed,       // the last attempt failed (see the log)
  kDone,         // trained and every requested step written
};
const char* RunStateName(RunState s);

struct RunStatus {
  RunState state = RunState::kNotStarted;
  int episodes_done = 0;  // as of the last checkpoint (progress.csv)
  std::string failure;    // kFailed: the reason the task recorded
};

RunStatus InspectRun(const std::string& dir, const SweepRun& run);

// One task per run at a time: an flock on DIR/_sweep/state/RUN.lock, held
// while the object lives (the kernel drops it when the process ends, however
// it ends). Throws pf::Error if another task holds the run.
class RunTaskLock {
 public:
  RunTaskLock(const std::string& dir, const SweepRun& run);
  ~RunTaskLock();
  RunTaskLock(const RunTaskLock&) = delete;
  RunTaskLock& operator=(const RunTaskLock&) = delete;

 private:
  int fd_ = -1;
};

// Markers the task writes in DIR/_sweep/state/.
void MarkRunDone(const std::string& dir, const SweepRun& run);
void MarkRunFailed(const std::string& dir, const SweepRun& run, const std::string& why);
void ClearRunFailure(const std::string& dir, const SweepRun& run);

}  // namespace pf
