#include "study/describe.h"
#include "cli/robustness_command.h"

#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "cli/options.h"
#include "common/console_text.h"
#include "common/io.h"
#include "common/progress_eta.h"
#include "common/run_lock.h"
#include "config/config.h"
#include "eval/provenance.h"
#include "study/robustness.h"

namespace pf::cli {

namespace {

struct RobustnessOptions {
  std::vector<std::string> policies;  // driven beside the controllers
  bool shield = false;                // each policy also under the shield
  std::string conditions_file;        // empty: the built-in grid
  TrackOptions tracks;
  std::optional<int> threads;
  std::string out;  // empty: runs/robustness, only overwritten with --force
  bool force = false;
  ConfigOptions config;
};

int RunRobustnessCommand(const RobustnessOptions& o) {
  if (!o.tracks.path_csv.empty())
    throw UsageError("robustness: drives test tracks or a folder of paths (--paths DIR), not --path");
  Config base = o.config.Resolve();
  ApplyTrackOptions(o.tracks, base.eval);
  const std::string out = OutputFolderOf(o.out, "runs/robustness", "robustness.json", o.force);
  const std::vector<NamedPath> paths = LoadTrackPaths(o.tracks, base.path.waypoint_spacing);
  const std::vector<Condition> conditions =
      o.conditions_file.empty() ? DefaultConditions() : LoadConditions(o.conditions_file);
  if (o.shield && o.policies.empty()) throw UsageError("robustness: --shield wraps each --policy; give one");
  const std::vector<Entrant> entrants = DefaultEntrants(o.policies, o.shield);
  const OutputFolderLock lock(out, ClearRobustness);
  std::size_t done = 0;
  const std::size_t total = conditions.size() * entrants.size();
  ProgressMeter meter(total);
  if (paths.empty())
    std::fprintf(stderr, "pathfollow: %zu controllers x %zu conditions on %d tracks\n", entrants.size(),
                 conditions.size(), base.eval.tracks);
  else
    std::fprintf(stderr, "pathfollow: %zu controllers x %zu conditions on %zu paths in %s\n", entrants.size(),
                 conditions.size(), paths.size(), o.tracks.paths_dir.c_str());
  RobustnessResult r =
      RunRobustness(base, conditions, entrants, base.eval, o.threads.value_or(2), [&](const RobustnessRow& row) {
        meter.Set(++done);
        std::fprintf(stderr, "pathfollow: [%zu/%zu] %-22s %-28s %2d/%zu completed, avg cte %.3f m · %s\n", done,
                     total, row.entrant.c_str(), conditions[row.condition].name.c_str(), CompletedTracks(row.result),
                     row.result.tracks.size(), row.result.average.avg_cte, meter.TimeText().c_str());
      }, paths);
  r.provenance_json = RobustnessProvenanceJson(base, o.policies, o.conditions_file, PATHFOLLOW_VERSION,
                                               RecordedCommandLine(), o.tracks.paths_dir, paths);
  SaveConfig(base, out);
  WriteRobustness(r, out);
  PrintDocument(RobustnessMarkdown(r));
  std::fprintf(stderr, "pathfollow: wrote %s/robustness.{md,csv,json}, figures/ and config.toml\n", out.c_str());
  return 0;
}

}  // namespace

Command AddRobustnessCommand(CLI::App& root) {
  auto o = std::make_shared<RobustnessOptions>();
  CLI::App* app = root.add_subcommand(
      "robustness", "every controller and each --policy over a grid of real-world conditions, one table");
  app->add_option("--policy", o->policies, "also drive this policy (repeatable)")->type_name("FILE");
  AddShieldFlag(*app, o->shield, "also drive each --policy");
  app->add_option("--conditions", o->conditions_file,
                  "TOML file of [[condition]] tables: name, group, magnitude, set = [\"section.key=value\", ...] "
                  "(default: the built-in grid, docs/robustness.md)")
      ->type_name("FILE");
  AddTrackOptions(*app, o->tracks);
  AddCountOption(*app, "--threads", o->threads, 64, "worker threads (default 2; the results do not depend on it)");
  AddOutAndForce(*app, o->out, o->force, "runs/robustness");
  AddConfigOptions(*app, o->config);
  return {app, [o] { return RunRobustnessCommand(*o); }};
}

}  // namespace pf::cli
