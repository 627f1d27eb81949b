// `pathfollow falsify` (search for the tracks that break a controller,
// eval/falsify.h) and `pathfollow domain` (the grid of track difficulty and
// perturbation where each controller completes, eval/domain.h);
// docs/safety.md.
#pragma once

#include "cli/commands.h"

namespace pf::cli {

Command AddFalsifyCommand(CLI::App& root);
Command AddDomainCommand(CLI::App& root);

}  // namespace pf::cli
