#include "cli/sweep_command.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>

#include <CLI/CLI.hpp>

#include "cli/options.h"
#include "common/console_text.h"
#include "common/error.h"
#include "common/io.h"
#include "common/run_lock.h"
#include "report/summary.h"
#include "sweep/launch.h"
#include "sweep/run_state.h"

namespace pf::cli {

namespace {

std::atomic<bool> g_sweep_interrupt{false};

extern "C" void OnSweepInterrupt(int) { g_sweep_interrupt.store(true); }

// Ctrl-C, and SIGTERM from Slurm or a launcher: stop with checkpoints.
void CatchStopSignals() {
  std::signal(SIGINT, OnSweepInterrupt);
  std::signal(SIGTERM, OnSweepInterrupt);
}

struct SweepOptions {
  std::string file;
  std::string out;
  std::string launcher = "local";
  std::optional<int> jobs;
  bool dry_run = false;
  std::string time, partition;  // override [slurm]
  std::vector<std::string> only;  // --runs: a subset of the plan
};

struct StatusOptions {
  std::string dir;
};

struct TaskOptions {
  std::string dir;
  std::string run;
  std::optional<int> index;
};

std::string Duration(double seconds) {
  const long s = static_cast<long>(seconds);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  return buf;
}

int RunSweepLocally(const std::string& dir, const SweepPlan& plan, int jobs, const std::vector<std::string>& only) {
  const bool tty = ::isatty(2);
  const auto start = std::chrono::steady_clock::now();
  auto last_line = start - std::chrono::hours(1);
  const int status = RunSweepLocal(dir, plan, jobs, SelfExecutable(), &g_sweep_interrupt, [&](const LocalProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    const bool final = p.running == 0;
    if (!tty && !final && now - last_line < std::chrono::seconds(30)) return;
    last_line = now;
    const double pct = p.episodes_total > 0 ? 100.0 * double(p.episodes_done) / double(p.episodes_total) : 0.0;
    std::fprintf(stderr, "%ssweep %s: %d/%d runs done, %d running, %d waiting, %d failed; episodes %lld/%lld (%.1f %%), %s%s",
                 tty ? "\r\033[K" : "", plan.name.c_str(), p.done, p.total, p.running, p.waiting, p.failed,
                 p.episodes_done, p.episodes_total, pct,
                 Duration(std::chrono::duration<double>(now - start).count()).c_str(), tty ? "" : "\n");
  }, only);
  if (tty) std::fputc('\n', stderr);
  if (status == kTaskInterrupted)
    std::fprintf(stderr, "pathfollow: sweep stopped; the running runs saved checkpoints; run the same command to continue\n");
  else if (status != kTaskDone)
    std::fprintf(stderr, "pathfollow: some runs failed; `pathfollow sweep status %s` says which (logs in %s/_sweep/logs)\n",
                 dir.c_str(), dir.c_str());
  else
    std::fprintf(stderr, "pathfollow: sweep done; `pathfollow summarize %s` for the statistics\n", dir.c_str());
  return status;
}

int RunSweep(const SweepOptions& o) {
  if (o.file.empty()) throw UsageError("sweep: give a sweep file (or the subcommand status or task)");
  if (o.out.empty()) throw UsageError("sweep: --out DIR is required");
  SweepSpec spec = LoadSweepFile(o.file);
  if (!o.time.empty()) spec.slurm.time = o.time;
  if (!o.partition.empty()) spec.slurm.partition = o.partition;
  if (const std::string err = spec.slurm.Validate(); !err.empty()) throw UsageError("sweep: " + err);
  const SweepPlan plan = ExpandSweep(spec);
  for (const std::string& name : o.only) FindRun(plan, name);  // an unknown name fails before anything runs
  if (o.dry_run && o.launcher == "local") {
    std::printf("sweep %s: %zu runs into %s (dry run, nothing written)\n", plan.name.c_str(), plan.runs.size(),
                o.out.c_str());
    for (const SweepRun& r : plan.runs) {
      std::printf("  %s:", r.name.c_str());
      for (const std::string& s : r.overrides) std::printf(" --set %s", s.c_str());
      std::printf("\n");
    }
    return 0;
  }
  const std::string sweep_text = ReadFile(o.file, kConfigFileLimit);
  if (o.launcher == "slurm") CheckSlurmFolder(o.out);  // before anything is written
  // One launcher per sweep folder, from before the plan is written to the
  // end: a second launcher (local or Slurm) on the same --out stops here.
  MakeDirs(SweepMetaDir(o.out));
  RunLock lock(SweepMetaDir(o.out));
  WritePlan(plan, sweep_text, o.out);
  if (o.launcher == "slurm") {
    std::string job;
    const std::string script = SubmitSlurmSweep(o.out, plan, SelfExecutable(), o.dry_run, &job, o.only);
    if (!o.dry_run && job.empty()) {
      std::fprintf(stderr, "pathfollow: every run of %s is done; nothing submitted\n", o.out.c_str());
    } else if (o.dry_run) {
      std::fprintf(stderr, "pathfollow: wrote %s (not submitted: --dry-run)\n", script.c_str());
    } else {
      std::printf("%s\n", job.c_str());
      std::fprintf(stderr, "pathfollow: submitted %s as job %s; `pathfollow sweep status %s` follows it\n",
                   script.c_str(), job.c_str(), o.out.c_str());
    }
    return 0;
  }
  CatchStopSignals();
  const unsigned cores = std::thread::hardware_concurrency();
  return RunSweepLocally(o.out, plan, o.jobs.value_or(cores > 0 ? static_cast<int>(cores) : 1), o.only);
}

int RunSweepStatus(const StatusOptions& o) {
  const SweepPlan plan = LoadPlan(o.dir);
  PrintDocument(SweepStatusTable(o.dir, plan));
  return 0;
}

int RunTask(const TaskOptions& o) {
  const SweepPlan plan = LoadPlan(o.dir);
  if (o.run.empty() == !o.index.has_value()) throw UsageError("sweep task: give one of RUN or --index K");
  const SweepRun* run = nullptr;
  if (o.index) {
    if (*o.index >= static_cast<int>(plan.runs.size()))
      throw UsageError("sweep task: --index " + std::to_string(*o.index) + ": the sweep has " +
                       std::to_string(plan.runs.size()) + " runs (0.." + std::to_string(plan.runs.size() - 1) + ")");
    run = &plan.runs[static_cast<std::size_t>(*o.index)];
  } else {
    run = &FindRun(plan, o.run);
  }
  CatchStopSignals();
  const int status = RunSweepTask(o.dir, plan, *run, SelfExecutable(), &g_sweep_interrupt);
  if (status == kTaskFailed) {
    std::fprintf(stderr, "pathfollow: sweep task %s failed: %s\n", run->name.c_str(),
                 InspectRun(o.dir, *run).failure.c_str());
  }
  return status;
}

}  // namespace

int RunSummarizeSweep(const std::string& dir, const std::string& eval_dir, const std::string& out) {
  const SweepPlan plan = LoadPlan(dir);
  std::vector<RunGroup> groups;
  std::size_t unfinished = 0;
  for (const std::string& setting : plan.settings) {
    RunGroup g;
    g.name = setting;
    for (const SweepRun& r : plan.runs) {
      if (r.setting != setting) continue;
      if (InspectRun(dir, r).state != RunState::kDone) {
        ++unfinished;
        continue;
      }
      g.run_dirs.push_back(SweepRunDir(dir, r));
      g.labels.push_back(r.name);
    }
    if (!g.run_dirs.empty()) groups.push_back(std::move(g));
  }
  if (groups.empty()) throw Error(dir + ": no run of the sweep is done yet (see `pathfollow sweep status " + dir + "`)");
  if (unfinished > 0)
    std::fprintf(stderr, "pathfollow: %zu of %zu runs are not done yet; summarizing the others\n", unfinished,
                 plan.runs.size());
  const std::vector<GroupSummary> summary = SummarizeGroups(groups, TableOneBar{}, eval_dir);
  const std::string md = "# Sweep " + plan.name + (eval_dir == "eval" ? "" : " (" + eval_dir + ")") + "\n\n" +
                         GroupSummaryMarkdown(summary);
  PrintDocument(md);
  const std::string folder = dir + "/summary";
  MakeDirs(folder);
  std::string stem = out.empty() ? folder + "/summary" + (eval_dir == "eval" ? "" : "_" + eval_dir) : out;
  if (stem.size() > 3 && stem.compare(stem.size() - 3, 3, ".md") == 0) stem.resize(stem.size() - 3);
  if (const std::size_t slash = stem.rfind('/'); slash != std::string::npos) MakeDirs(stem.substr(0, slash));
  WriteFileAtomic(stem + ".md", md);
  WriteFileAtomic(stem + ".json", GroupSummaryJson(summary));
  for (const auto& [name, svg] : GroupCurveFigures(groups)) WriteFileAtomic(folder + "/" + name, svg);
  std::fprintf(stderr, "pathfollow: wrote %s.{md,json} and %s/curve_*.svg\n", stem.c_str(), folder.c_str());
  return 0;
}

Command AddSweepCommand(CLI::App& root) {
  auto o = std::make_shared<SweepOptions>();
  auto st = std::make_shared<StatusOptions>();
  auto task = std::make_shared<TaskOptions>();
  CLI::App* app = root.add_subcommand(
      "sweep", "run a study (settings x seeds from a sweep file) locally or as a Slurm array job; resumable");
  app->add_option("sweep_file", o->file, "the sweep file (TOML, docs/sweeps.md)")->type_name("SWEEP.toml");
  app->add_option("--out", o->out, "the sweep folder: one run folder per setting and seed, and _sweep/")
      ->type_name("DIR");
  app->add_option("--launcher", o->launcher, "local (default): child processes here; slurm: an sbatch array job")
      ->type_name("local|slurm")
      ->check(CLI::IsMember({"local", "slurm"}).description(""));
  AddCountOption(*app, "--jobs", o->jobs, 1024, "local: runs at a time (default: the number of cores)");
  app->add_flag("--dry-run", o->dry_run, "local: list the runs; slurm: write the array script without submitting");
  app->add_option("--time", o->time, "slurm: time limit per run (overrides slurm.time), e.g. 00:30:00")
      ->type_name("TIME");
  app->add_option("--runs", o->only, "only these runs of the sweep, e.g. default_s1,default_s2 (default: all)")
      ->type_name("RUN,...")
      ->delimiter(',')
      ->allow_extra_args(false);
  app->add_option("--partition", o->partition, "slurm: partition (overrides slurm.partition)")->type_name("NAME");

  CLI::App* status = app->add_subcommand("status", "the state of each run of a sweep (folders, squeue, sacct)");
  status->add_option("dir", st->dir, "the sweep folder")->type_name("DIR")->required();

  CLI::App* task_app = app->add_subcommand("task", "run one run of a sweep to the end (what the launchers start)");
  task_app->add_option("dir", task->dir, "the sweep folder")->type_name("DIR")->required();
  task_app->add_option("run", task->run, "the run's name, e.g. default_s1")->type_name("RUN");
  task_app->add_option_function<int>("--index", [task](const int& k) { task->index = k; },
                                     "the run's position in the plan, from 0 (Slurm's array task id)")
      ->type_name("K")
      ->check(IntegerIn(0, 1000000));

  return {app, [=] {
            if (status->parsed()) return RunSweepStatus(*st);
            if (task_app->parsed()) return RunTask(*task);
            return RunSweep(*o);
          }};
}

}  // namespace pf::cli
