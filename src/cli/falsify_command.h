// `pathfollow falsify`: search for the tracks that break a controller
// (study/falsify.h); docs/safety.md.
#pragma once

#include "cli/commands.h"

namespace pf::cli {

Command AddFalsifyCommand(CLI::App& root);

}  // namespace pf::cli
