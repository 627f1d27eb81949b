// `pathfollow train`: runs or resumes a training run (DDPG, TD3 or SAC,
// agent.algorithm), then evaluates the final policy on the test tracks
// (RUN/eval/).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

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
  // Shortcuts for --set of one setting each (ShortcutSets).
  std::string algorithm;  // agent.algorithm
  std::string seed;       // train.seed
  bool tensorboard = false;  // train.tensorboard = true
  ConfigOptions config;
};

// The shortcuts given, as the --set assignments they stand for. A shortcut
// and a --set of the same setting together are an error (which would win
// is not obvious).
std::vector<std::string> ShortcutSets(const TrainCommandOptions& o) {
  std::vector<std::pair<std::string, std::string>> given;  // option, assignment
  if (!o.algorithm.empty()) given.push_back({"--algorithm", "agent.algorithm=" + o.algorithm});
  if (!o.seed.empty()) given.push_back({"--seed", "train.seed=" + o.seed});
  if (o.tensorboard) given.push_back({"--tensorboard", "train.tensorboard=true"});
  std::vector<std::string> sets;
  for (const auto& [option, assignment] : given) {
    const std::string key = assignment.substr(0, assignment.find('=') + 1);
    for (const std::string& s : o.config.sets)
      if (s.rfind(key, 0) == 0)
        throw UsageError("train: " + option + " and --set " + s + " set the same setting; give one");
    sets.push_back(assignment);
  }
  return sets;
}

int RunTrain(const TrainCommandOptions& o) {
  if (o.out.empty() && o.resume.empty()) throw UsageError("train: give one of --out RUN or --resume RUN");
  TrainOptions opts;
  Config cfg;
  if (!o.resume.empty()) {
    if (!o.config.file.empty() || !o.config.sets.empty() || !ShortcutSets(o).empty())
      throw UsageError(
          "train --resume: the run's own config.toml is used; --config, --set, --algorithm, --seed and "
          "--tensorboard are not allowed");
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
    ConfigOptions with_shortcuts = o.config;
    for (const std::string& s : ShortcutSets(o)) with_shortcuts.sets.push_back(s);
    cfg = with_shortcuts.Resolve();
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
  CLI::App* app = root.add_subcommand(
      "train", "train a DDPG, TD3 or SAC agent (agent.algorithm; resumable; Ctrl-C saves a checkpoint)");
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
  app->add_option("--algorithm", o->algorithm, "the learner: ddpg, td3 or sac (the same as --set agent.algorithm=A)")
      ->type_name("A");
  app->add_option("--seed", o->seed, "the run seed (the same as --set train.seed=N)")->type_name("N");
  app->add_flag("--tensorboard", o->tensorboard,
                "also write TensorBoard event files into RUN/tensorboard (the same as --set train.tensorboard=true)");
  AddConfigOptions(*app, o->config, "train.epochs=2");
  return {app, [o] { return RunTrain(*o); }};
}

}  // namespace pf::cli
