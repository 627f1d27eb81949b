#include "common/run_lock.h"
#include "cli/falsify_command.h"

#include <cstdio>
#include <memory>

#include "cli/options.h"
#include "common/console_text.h"
#include "common/io.h"
#include "common/progress_eta.h"
#include "config/config.h"
#include "study/falsify.h"

namespace pf::cli {

namespace {

struct FalsifyOptions {
  std::string controller;
  std::string policy_file;
  bool shield = false;
  FalsifyParams params;
  std::optional<int> budget, local_evaluations, keep, threads;
  std::vector<double> v_avg_range, steer_range;  // empty: the generator's
  std::string out;
  ConfigOptions config;
};

int RunFalsify(FalsifyOptions o) {
  if (o.controller.empty() == o.policy_file.empty())
    throw UsageError("falsify: give one of --controller or --policy");
  const Config cfg = o.config.Resolve();
  FalsifyParams& p = o.params;
  SetBoxFromGenerator(cfg.path, &p);
  if (!o.v_avg_range.empty()) p.v_avg_lo = o.v_avg_range[0], p.v_avg_hi = o.v_avg_range[1];
  if (!o.steer_range.empty()) p.steer_lo_deg = o.steer_range[0], p.steer_hi_deg = o.steer_range[1];
  if (o.budget) p.budget = *o.budget;
  if (o.local_evaluations) p.local_evaluations = *o.local_evaluations;
  if (o.keep) p.keep = *o.keep;
  if (o.threads) p.threads = *o.threads;
  if (const std::string err = p.Validate(); !err.empty()) throw UsageError(err);
  // Built once here, so that a bad name or file fails before the search.
  const std::string name = MakeDriver(o.controller, o.policy_file, cfg, o.shield)->name();
  const DriverFactory make = [&] { return MakeDriver(o.controller, o.policy_file, cfg, o.shield); };
  std::fprintf(stderr, "pathfollow: falsifying %s: %d episodes of search and %d random tracks\n", name.c_str(),
               p.budget, p.budget);
  const OutputFolderLock lock(o.out, ClearFalsify);
  ProgressMeter meter(static_cast<std::size_t>(2 * p.budget));
  double last_line = 0.0;
  const FalsifyResult r = Falsify(cfg, make, p, [&](const std::string& phase, int done, int most, bool phase_done) {
    meter.Set(static_cast<std::size_t>(done));
    // A line at the end of each phase, and every 5 s within one.
    if (!phase_done && meter.ElapsedSeconds() - last_line < 5.0) return;
    last_line = meter.ElapsedSeconds();
    std::fprintf(stderr, "pathfollow: [%d/%d] %s%s · %s\n", done, most, phase.c_str(), phase_done ? " done" : "",
                 meter.TimeText().c_str());
  });
  SaveConfig(cfg, o.out);
  WriteFalsify(r, cfg, make, o.out);
  PrintDocument(FalsifyMarkdown(r));
  std::fprintf(stderr, "pathfollow: wrote %s/falsify.{md,csv,json}, episodes.csv, tracks/ and config.toml\n",
               o.out.c_str());
  return 0;
}

}  // namespace

Command AddFalsifyCommand(CLI::App& root) {
  auto o = std::make_shared<FalsifyOptions>();
  CLI::App* app = root.add_subcommand(
      "falsify", "search track seeds and generator settings for the tracks that break a controller or policy");
  CLI::Option* controller =
      app->add_option("--controller", o->controller, "classical controller to falsify")->type_name("NAME");
  app->add_option("--policy", o->policy_file, "a trained policy file (.safetensors), instead of --controller")
      ->type_name("FILE")
      ->excludes(controller);
  AddShieldFlag(*app, o->shield, "drive the controller or policy");
  AddCountOption(*app, "--budget", o->budget, 1000000,
                 "episodes of the search, 10..1e6; the random baseline drives as many (default 2000)");
  app->add_option("--seed", o->params.seed, "seed of the search: the same seed gives the same finds (default 0)")
      ->type_name("S")
      ->check(kUnsigned64);
  app->add_option("--algorithm", o->params.algorithm,
                  "NLopt local optimiser: sbplx (default), bobyqa, cobyla or neldermead")
      ->type_name("NAME");
  AddCountOption(*app, "--local-evaluations", o->local_evaluations, 10000,
                 "episodes per local search, 5..10000 (default 15)");
  app->add_option("--v-avg-range", o->v_avg_range,
                  "v_avg searched [m/s] (default: path.v_avg_min,path.v_avg_max)")
      ->type_name("LO,HI")
      ->delimiter(',')
      ->expected(2)
      ->allow_extra_args(false);
  app->add_option("--steer-range", o->steer_range,
                  "steering ranges searched [deg] (default: 0,path.steer_req_max_deg)")
      ->type_name("LO,HI")
      ->delimiter(',')
      ->expected(2)
      ->allow_extra_args(false);
  app->add_option("--local-step", o->params.local_step,
                  "first step of a local search, share of the box's width, 0.001..0.5 (default 0.25)")
      ->type_name("F");
  app->add_option("--local-tolerance", o->params.local_tolerance,
                  "a local search ends when its steps are below this share of the box, 1e-9..0.1 (default 0.001)")
      ->type_name("F");
  app->add_option("--screen-fraction", o->params.screen_fraction,
                  "share of the budget on random candidates before the local searches, 0.05..1 (default 0.5)")
      ->type_name("F");
  AddCountOption(*app, "--keep", o->keep, 1000, "worst tracks saved, one per seed (default 10)");
  AddCountOption(*app, "--threads", o->threads, 64, "worker threads (default 2; the results do not depend on it)");
  app->add_option("--out", o->out, "output folder")->type_name("DIR")->required();
  AddConfigOptions(*app, o->config, "path.v_avg_max=25 (the box searched is the generator's)");
  return {app, [o] { return RunFalsify(*o); }};
}

}  // namespace pf::cli
