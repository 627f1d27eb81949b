#include "cli/obs_stats_command.h"

#include <cstdio>
#include <memory>

#include "agent/policy.h"
#include "agent/policy_file.h"
#include "cli/options.h"
#include "common/io.h"
#include "study/obs_rollouts.h"

namespace pf::cli {

namespace {

struct ObsStatsOptions {
  std::string policy_file;
  std::string out;
  std::optional<int> episodes;
  std::uint64_t first_seed = 0;
  ConfigOptions config;
};

int RunObsStats(const ObsStatsOptions& o) {
  const Config cfg = o.config.Resolve();
  TensorFile file = LoadTensorFile(o.policy_file);
  PolicyController policy(o.policy_file, cfg.policy);
  const ObsStats stats = ObsStatsFromRollouts(cfg, policy, o.episodes.value_or(100), o.first_seed);
  file.metadata["obs_stats"] = ObsStatsToJson(stats);
  SaveTensorFile(file, o.out);
  PolicyController check(o.out);  // the file written loads, statistics included
  std::fprintf(stderr, "pathfollow: wrote %s with observation statistics (%s)\n", o.out.c_str(),
               stats.source.c_str());
  return 0;
}

}  // namespace

Command AddObsStatsCommand(CLI::App& root) {
  auto o = std::make_shared<ObsStatsOptions>();
  CLI::App* app = root.add_subcommand(
      "obs-stats", "add observation statistics (for the shield's out-of-distribution check) to a policy file, "
                   "from the policy's own drives on training tracks");
  app->add_option("--policy", o->policy_file, "the policy file")->type_name("FILE")->required();
  app->add_option("--out", o->out, "the policy file with statistics (may be the --policy file itself)")
      ->type_name("FILE")
      ->required();
  AddCountOption(*app, "--episodes", o->episodes, 100000, "training tracks driven (default 100)");
  app->add_option("--first-seed", o->first_seed, "seed of the first track, below 1e12 (default 0)")
      ->type_name("S")
      ->check(kUnsigned64);
  AddConfigOptions(*app, o->config, "path.v_avg_max=20 (give the policy's training config, e.g. "
                                    "models/default/config.toml, with --config)");
  return {app, [o] { return RunObsStats(*o); }};
}

}  // namespace pf::cli
