// `pathfollow path import`: the path along a lane of an OpenDRIVE map
// (track/opendrive.h, docs/cli.md).
#pragma once

#include "cli/commands.h"

namespace pf::cli {

// Adds `import` to the `path` subcommand that AddPathGenerateCommand made.
Command AddPathImportCommand(CLI::App& root);

}  // namespace pf::cli
