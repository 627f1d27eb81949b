#include "common/run_lock.h"
#include "cli/domain_command.h"

#include <cstdio>
#include <memory>

#include "cli/options.h"
#include "common/console_text.h"
#include "common/io.h"
#include "common/progress_eta.h"
#include "config/config.h"
#include "study/domain.h"

namespace pf::cli {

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
  const OutputFolderLock lock(o.out, ClearDomain);
  std::size_t done = 0;
  ProgressMeter meter(total);
  double last_line = 0.0;
  const DomainResult r = RunDomain(cfg, entrants, p, [&](const DomainCell& c) {
    meter.Set(++done);
    // A line every 20 cells or 5 s, and the last.
    if (done % 20 == 0 || done == total || meter.ElapsedSeconds() - last_line >= 5.0) {
      last_line = meter.ElapsedSeconds();
      std::fprintf(stderr, "pathfollow: [%zu/%zu] cells driven · %s\n", done, total, meter.TimeText().c_str());
    }
    (void)c;
  });
  SaveConfig(cfg, o.out);
  WriteDomain(r, cfg.shield.fallback, o.out);
  PrintDocument(DomainMarkdown(r, cfg.shield.fallback));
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
