// `pathfollow train`: runs or resumes a DDPG training run, then evaluates the
// final policy on the test tracks (RUN/eval/).
#include <csignal>
#include <cstdio>

#include "agent/policy.h"
#include "agent/trainer.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "common/error.h"
#include "common/io.h"
#include "eval/results_io.h"

namespace pf::cli {

namespace {

std::atomic<bool> g_interrupt{false};

extern "C" void OnInterrupt(int) { g_interrupt.store(true); }

}  // namespace

int Train(int argc, char** argv) {
  Args args("pathfollow train (--out RUN | --resume RUN) [--config FILE] [--set K=V]... [--no-eval]",
            {{"out", "RUN", "new run folder: config.toml, progress.csv, checkpoint.bin, policy.safetensors"},
             {"resume", "RUN", "continue a stopped run from its checkpoint (its config is reused)"},
             {"stop-after", "N", "stop with a checkpoint after N episodes of this process (for tests)"},
             {"no-eval", "", "skip the evaluation on the test tracks at the end"},
             {"quiet", "", "no live progress line"},
             {"config", "FILE", "TOML config file (see `pathfollow config`)"},
             {"set", "SECTION.KEY=VALUE", "override one setting, e.g. train.epochs=2", true}});
  args.Parse(argc, argv, 2);
  if (args.help()) {
    std::fputs(args.HelpText().c_str(), stdout);
    return 0;
  }
  if (!args.positional().empty()) throw Error("train: unexpected argument '" + args.positional()[0] + "'");
  if (args.Has("out") == args.Has("resume")) throw Error("train: give exactly one of --out RUN or --resume RUN");
  TrainOptions opts;
  Config cfg;
  if (args.Has("resume")) {
    if (args.Has("config") || args.Has("set"))
      throw Error("train --resume: the run's own config.toml is used; --config and --set are not allowed");
    opts.run_dir = args.Get("resume");
    opts.resume = true;
    if (!FileExists(opts.run_dir + "/checkpoint.bin"))
      throw Error(opts.run_dir + ": no checkpoint.bin to resume from");
    cfg = LoadRunConfig(opts.run_dir);
  } else {
    opts.run_dir = args.Get("out");
    cfg = ResolveConfig(args.Get("config"), args.GetAll("set"));
  }
  opts.stop_after_episodes = static_cast<int>(args.GetInt("stop-after", -1, 1, 100000000));
  opts.progress_line = !args.Has("quiet");
  opts.interrupt = &g_interrupt;
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);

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
  if (!args.Has("no-eval")) {
    PolicyController policy(s.policy_file);
    PathFollowEnv env = MakeEnv(cfg);
    const EvalResult r = EvaluateOnSeeds(policy, env, cfg.eval, true);
    WriteEvalResults(r, opts.run_dir + "/eval");
    WriteFileAtomic(opts.run_dir + "/eval/config.toml", ConfigToToml(cfg));
    std::fputs(ResultsMarkdown(r).c_str(), stdout);
  }
  return 0;
}

}  // namespace pf::cli
