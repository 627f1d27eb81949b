// `pathfollow obs-stats`: adds observation statistics to a policy file that
// has none (study/obs_rollouts.h, docs/safety.md).
#pragma once

#include "cli/commands.h"

namespace pf::cli {

Command AddObsStatsCommand(CLI::App& root);

}  // namespace pf::cli
