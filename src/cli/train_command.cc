// `pathfollow train`: runs or resumes a DDPG training run, then evaluates the
// final policy on the test tracks (RUN/eval/).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>

#include "agent/policy.h"
#include "common/console_text.h"
#include "train/trainer.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "common/error.h"
#include "common/io.h"
#include "common/run_lock.h"
#include "eval/results_io.h"

namespace pf::cli {

namespace {

std::atomic<bool> g_interrupt{false};

extern "C" void OnInterrupt(int) { g_interrupt.store(true); }

struct TrainCommandOptions {
  std::string out;
  std::string resume;
  std::optional<int> stop_after;
  bool no_eval = false;
  bool quiet = false;
  ConfigOptions config;
};

int RunTrain(const TrainCommandOptions& o) {
  if (o.out.empty() && o.resume.empty()) throw UsageError("train: give one of --out RUN or --resume RUN");
  TrainOptions opts;
  Config cfg;
  if (!o.resume.empty()) {
    if (!o.config.file.empty() || !o.config.sets.empty())
      throw UsageError("train --resume: the run's own config.toml is used; --config and --set are not allowed");
    opts.run_dir = o.resume;
    opts.resume = true;
    if (!HoldsCheckpoint(opts.run_dir)) {
      // A run still before its first checkpoint: name the process training it.
      if (FileExists(opts.run_dir + "/.lock")) {
        const RunLock in_use(opts.run_dir);
      }
      throw Error(opts.run_dir + ": no " + std::string(kCheckpointFileName) + " to resume from");
    }
    cfg = LoadRunConfig(opts.run_dir);
  } else {
    opts.run_dir = o.out;
    cfg = o.config.Resolve();
  }
  opts.stop_after_episodes = o.stop_after.value_or(-1);
  opts.progress_line = !o.quiet;
  opts.interrupt = &g_interrupt;
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);

  // The final evaluation writes into the run folder, so it runs inside
  // Train, under the run's lock (docs/reliability.md, one writer per run).
  std::string results_markdown;
  if (!o.no_eval)
    opts.on_finished = [&](const TrainSummary& s) {
      std::signal(SIGINT, SIG_DFL);  // Ctrl-C during the evaluation stops it at once
      std::signal(SIGTERM, SIG_DFL);
      PolicyController policy(s.policy_file);
      PathFollowEnv env = MakeEnv(cfg);
      const EvalResult r = EvaluateOnSeeds(policy, env, cfg.eval, true);
      WriteEvalResults(r, opts.run_dir + "/eval");
      WriteFileAtomic(opts.run_dir + "/eval/config.toml", ConfigToToml(cfg));
      results_markdown = ResultsMarkdown(r);
    };

  const TrainSummary s = pf::Train(cfg, opts);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  std::fprintf(stderr, "pathfollow: %d episodes, %ld steps, %.1f s in this process\n", s.episodes_done,
               s.total_steps, s.wall_seconds);
  if (!s.finished) {
    std::fprintf(stderr, "pathfollow: checkpoint saved; continue with: pathfollow train --resume %s\n",
                 opts.run_dir.c_str());
    return g_interrupt.load() ? 130 : 0;
  }
  std::fprintf(stderr, "pathfollow: wrote %s (%s)\n", s.policy_file.c_str(), s.selection.c_str());
  PrintDocument(results_markdown);
  return 0;
}

}  // namespace

Command AddTrainCommand(CLI::App& root) {
  auto o = std::make_shared<TrainCommandOptions>();
  CLI::App* app = root.add_subcommand("train", "train a DDPG agent (resumable; Ctrl-C saves a checkpoint)");
  CLI::Option* out =
      app->add_option("--out", o->out,
                      "new run folder: config.toml, progress.csv, checkpoint.safetensors, policy.safetensors")
          ->type_name("RUN");
  app->add_option("--resume", o->resume,
                  "continue a stopped run from its checkpoint (its config is reused), instead of --out")
      ->type_name("RUN")
      ->excludes(out);
  AddCountOption(*app, "--stop-after", o->stop_after, 100000000,
                 "stop with a checkpoint after N episodes of this process (for tests)");
  app->add_flag("--no-eval", o->no_eval, "skip the evaluation on the test tracks at the end");
  app->add_flag("--quiet", o->quiet, "no live progress line");
  AddConfigOptions(*app, o->config, "train.epochs=2");
  return {app, [o] { return RunTrain(*o); }};
}

}  // namespace pf::cli
