#include "cli/falsify_command.h"

#include <cstdio>
#include <memory>

#include "cli/options.h"
#include "common/io.h"
#include "config/config.h"
#include "eval/domain.h"
#include "eval/falsify.h"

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
  const FalsifyResult r = Falsify(cfg, make, p, [](const std::string& phase, int done) {
    std::fprintf(stderr, "pathfollow: %s done (%d episodes)\n", phase.c_str(), done);
  });
  WriteFalsify(r, cfg, make, o.out);
  SaveConfig(cfg, o.out);
  std::fputs(FalsifyMarkdown(r).c_str(), stdout);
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

// ---- domain ----

namespace {

struct DomainOptions {
  std::vector<std::string> controllers;
  std::vector<std::string> policies;
  bool shield = false;
  DomainParams params;
  std::optional<int> tracks_per_cell, threads;
  std::string out;
  ConfigOptions config;
};

int RunDomainCommand(DomainOptions o) {
  if (o.controllers.empty() && o.policies.empty())
    throw UsageError("domain: give at least one --controller or --policy");
  if (o.shield && o.policies.empty()) throw UsageError("domain: --shield wraps each --policy; give one");
  const Config cfg = o.config.Resolve();
  DomainParams& p = o.params;
  if (o.tracks_per_cell) p.tracks_per_cell = *o.tracks_per_cell;
  if (o.threads) p.threads = *o.threads;
  if (p.axis == "none") p.axis.clear(), p.magnitudes = {0.0};
  if (const std::string err = p.Validate(); !err.empty()) throw UsageError(err);
  const std::vector<Entrant> entrants = DomainEntrants(o.controllers, o.policies, o.shield);
  // A bad axis name or magnitude fails before any driving.
  for (double m : p.magnitudes) DomainCellConfig(cfg, p, p.v_avg.front(), p.steer_deg.front(), m);
  const std::size_t total = p.v_avg.size() * p.steer_deg.size() * p.magnitudes.size() * entrants.size();
  std::fprintf(stderr, "pathfollow: %zu controllers x %zu cells, %d tracks each\n", entrants.size(),
               total / entrants.size(), p.tracks_per_cell);
  std::size_t done = 0;
  const DomainResult r = RunDomain(cfg, entrants, p, [&](const DomainCell& c) {
    ++done;
    if (done % 20 == 0 || done == total)
      std::fprintf(stderr, "pathfollow: [%zu/%zu] cells driven\n", done, total);
    (void)c;
  });
  WriteDomain(r, cfg.shield.fallback, o.out);
  SaveConfig(cfg, o.out);
  std::fputs(DomainMarkdown(r, cfg.shield.fallback).c_str(), stdout);
  std::fprintf(stderr, "pathfollow: wrote %s/domain.{md,csv}, figures/ and config.toml\n", o.out.c_str());
  return 0;
}

}  // namespace

Command AddDomainCommand(CLI::App& root) {
  auto o = std::make_shared<DomainOptions>();
  CLI::App* app = root.add_subcommand(
      "domain", "completion and cte of controllers over a grid of v_avg, curvature and a perturbation (heat maps)");
  app->add_option("--controller", o->controllers, "classical controller (repeatable)")->type_name("NAME");
  app->add_option("--policy", o->policies, "a trained policy file (repeatable)")->type_name("FILE");
  AddShieldFlag(*app, o->shield, "also drive each --policy");
  app->add_option("--v-avg", o->params.v_avg, "average reference speeds of the grid (default 5,10,15,20,25,30)")
      ->type_name("V,V,...")
      ->delimiter(',')
      ->allow_extra_args(false);
  app->add_option("--steer", o->params.steer_deg,
                  "ranges of the generator's steering requests [deg], the curvature axis (default 10,20,30,40,50)")
      ->type_name("D,D,...")
      ->delimiter(',')
      ->allow_extra_args(false);
  app->add_option("--axis", o->params.axis,
                  "a setting swept as the third axis, e.g. perturb.pose_noise, or none (default "
                  "perturb.action_delay)")
      ->type_name("SECTION.KEY");
  app->add_option("--magnitudes", o->params.magnitudes, "its values (default 0,0.1)")
      ->type_name("X,X,...")
      ->delimiter(',')
      ->allow_extra_args(false);
  AddCountOption(*app, "--tracks-per-cell", o->tracks_per_cell, 1000, "tracks driven in each cell (default 5)");
  app->add_option("--first-seed", o->params.first_seed, "seed of each cell's first track, >= 1e12 (default 1e12)")
      ->type_name("S")
      ->check(kUnsigned64);
  AddCountOption(*app, "--threads", o->threads, 64, "worker threads (default 2; the results do not depend on it)");
  app->add_option("--out", o->out, "output folder")->type_name("DIR")->required();
  AddConfigOptions(*app, o->config);
  return {app, [o] { return RunDomainCommand(*o); }};
}

}  // namespace pf::cli
