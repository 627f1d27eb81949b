// Running a sweep's plan (sweep/plan.h, docs/sweeps.md).
//
// A task runs one run to the end: the `pathfollow` subcommands a user would
// type (train --out or train --resume, then eval / robustness for the
// requested steps), each as a child process whose output is appended to the
// run's log. Being the very commands of a hand-run study, a sweep gives the
// same files as that study. A task is resumable at any point: what is done
// is on disk, and an interrupted training continues from its checkpoint.
//
// Launchers start tasks: the local one as child processes, a few at a time;
// the Slurm one as an sbatch array job, one array task per unfinished run.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "sweep/plan.h"

namespace pf {

// Exit statuses of a task (and of the local launcher).
constexpr int kTaskDone = 0;
constexpr int kTaskFailed = 1;
constexpr int kTaskInterrupted = 130;  // stopped by a signal with a checkpoint; run it again to continue

// The running program's own executable (to start the subcommands with).
std::string SelfExecutable();

// Runs argv[0] with argv, stdin from /dev/null and stdout and stderr
// appended to log_file; returns its exit status (128 + signal if it was
// killed). When *interrupt becomes true, the child is sent SIGTERM once and
// still waited for. Throws pf::Error if it cannot be started.
int RunChildProcess(const std::vector<std::string>& argv, const std::string& log_file,
                    const std::atomic<bool>* interrupt);

// Runs one run of the plan to the end (or until *interrupt); returns
// kTaskDone, kTaskFailed (with DIR/_sweep/state/RUN.failed saying why) or
// kTaskInterrupted.
int RunSweepTask(const std::string& dir, const SweepPlan& plan, const SweepRun& run, const std::string& exe,
                 const std::atomic<bool>* interrupt);

struct LocalProgress {
  int total = 0;  // runs this launcher is responsible for
  int done = 0, running = 0, failed = 0, waiting = 0;
  long long episodes_done = 0, episodes_total = 0;  // as of the runs' last checkpoints
};

// Runs every unfinished run of the plan, `jobs` tasks at a time, each a
// child process `EXE sweep task DIR RUN`; on_progress is called about every
// second. Returns kTaskDone if every run is done, kTaskInterrupted if
// stopped (the running tasks checkpoint), else kTaskFailed.
// `only`: if not empty, just these runs (names) of the plan.
int RunSweepLocal(const std::string& dir, const SweepPlan& plan, int jobs, const std::string& exe,
                  const std::atomic<bool>* interrupt, const std::function<void(const LocalProgress&)>& on_progress,
                  const std::vector<std::string>& only = {});

// The sweep folder goes into #SBATCH lines, which sbatch splits at spaces
// and in which it expands %: its absolute path must be one word of letters,
// digits and / . _ - + , = @ ~ :. Throws pf::Error naming the first other
// character and its position.
void CheckSlurmFolder(const std::string& dir);

// The sbatch array script for the given runs (indices into plan.runs); each
// array task runs `EXE sweep task DIR --index K` (CheckSlurmFolder first).
// See docs/sweeps.md for the signals: SIGUSR1 before the time limit
// checkpoints and requeues, SIGTERM (scancel, preemption) checkpoints and
// stops.

std::string SlurmArrayScript(const std::string& dir, const SweepPlan& plan, const std::vector<int>& indices,
                             const std::string& exe);

// Writes DIR/_sweep/slurm/array.sh for the unfinished runs and, unless
// dry_run, submits it with sbatch and records the job id in
// DIR/_sweep/slurm/jobs. Returns the script's path; *job_id is the
// submitted job ("" for a dry run or when every run is done).
// `only`: if not empty, just these runs (names) of the plan.
std::string SubmitSlurmSweep(const std::string& dir, const SweepPlan& plan, const std::string& exe, bool dry_run,
                             std::string* job_id, const std::vector<std::string>& only = {});

// One line per run: its state from the folder and, for submitted sweeps,
// from squeue (and sacct where the cluster keeps accounting). Markdown table.
std::string SweepStatusTable(const std::string& dir, const SweepPlan& plan);

}  // namespace pf
