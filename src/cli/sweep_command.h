// `pathfollow sweep`: a seed study or a grid of settings from one sweep
// file, run locally or as a Slurm array job; `sweep status DIR`; and
// `sweep task DIR RUN`, one run of a sweep (what the launchers start).
// See sweep/plan.h, sweep/launch.h and docs/sweeps.md.
#pragma once

#include "cli/commands.h"

namespace pf::cli {

Command AddSweepCommand(CLI::App& root);

// `pathfollow summarize DIR` for a sweep folder: per setting, the finished
// runs' table with bootstrap CIs and IQM, and the training curves with
// bands, into DIR/summary/ (or `out` for the table).
int RunSummarizeSweep(const std::string& dir, const std::string& eval_dir, const std::string& out);

}  // namespace pf::cli
