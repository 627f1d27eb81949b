#include "cli/robustness_command.h"

#include <cstdio>

#include "common/io.h"
#include "config/config.h"
#include "eval/robustness.h"

namespace pf::cli {

int RunRobustnessCommand(const RobustnessOptions& o) {
  Config base = ResolveConfig(o.config_file, o.overrides);
  base.eval.tracks = o.tracks;
  base.eval.first_seed = o.first_seed;
  const std::vector<Condition> conditions =
      o.conditions_file.empty() ? DefaultConditions() : LoadConditions(o.conditions_file);
  const std::vector<Entrant> entrants = DefaultEntrants(o.policies);
  std::size_t done = 0;
  const std::size_t total = conditions.size() * entrants.size();
  std::fprintf(stderr, "pathfollow: %zu controllers x %zu conditions on %d tracks\n", entrants.size(),
               conditions.size(), o.tracks);
  const RobustnessResult r =
      RunRobustness(base, conditions, entrants, base.eval, o.threads, [&](const RobustnessRow& row) {
        ++done;
        std::fprintf(stderr, "pathfollow: [%zu/%zu] %-22s %-28s %2d/%zu completed, avg cte %.3f m\n", done, total,
                     row.entrant.c_str(), conditions[row.condition].name.c_str(), CompletedTracks(row.result),
                     row.result.tracks.size(), row.result.average.avg_cte);
      });
  WriteRobustness(r, o.out);
  MakeDirs(o.out);
  WriteFileAtomic(o.out + "/config.toml", ConfigToToml(base));
  std::fputs(RobustnessMarkdown(r).c_str(), stdout);
  std::fprintf(stderr, "pathfollow: wrote %s/robustness.{md,csv,json} and figures/\n", o.out.c_str());
  return 0;
}

}  // namespace pf::cli
