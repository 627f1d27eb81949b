// A sweep file: a study of several settings x several seeds in one TOML
// file (docs/sweeps.md), read into a SweepSpec. sweep/plan.h expands it into
// runs; sweep/run_state.h tells each run's state from its folder.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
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

// Reads a sweep file; throws pf::Error "FILE:LINE: ..." on any problem.
SweepSpec LoadSweepFile(const std::string& file);

// Whether `s` may name a sweep, a setting or a run (a folder name): letters,
// digits and . _ = + -, not empty, not starting with . or _.
bool IsSafeSweepName(const std::string& s);

}  // namespace pf
