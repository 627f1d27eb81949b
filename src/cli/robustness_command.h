// `pathfollow robustness`: every registered controller and each given policy
// over a grid of conditions (study/robustness.h, docs/robustness.md).
#pragma once

#include "cli/commands.h"

namespace pf::cli {

Command AddRobustnessCommand(CLI::App& root);

}  // namespace pf::cli
