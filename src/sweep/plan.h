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

#include "sweep/sweep_file.h"

namespace pf {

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

// The most runs one sweep may have.
inline constexpr std::uint64_t kMaxSweepRuns = 10000;

// Expands and resolves every run's config; an invalid override throws
// pf::Error naming the sweep file and the setting, more than kMaxSweepRuns
// runs or a train.seed set elsewhere than in seeds throw too.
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

}  // namespace pf
