// `pathfollow domain`: the grid of track difficulty and perturbation where
// each controller completes (study/domain.h); docs/safety.md.
#pragma once

#include "cli/commands.h"

namespace pf::cli {

Command AddDomainCommand(CLI::App& root);

}  // namespace pf::cli
