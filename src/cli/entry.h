// The pathfollow command's entry point: parses `argv` as the `pathfollow`
// binary does and runs the command. A usage error (unknown option or
// command, missing or malformed value) prints one line "pathfollow: ..." to
// stderr and returns 2; an error of the core (pf::Error) prints one line and
// returns 1. The binary's main() (cli/main.cc) and the Python module's
// `python -m pathfollow` (python/cli_bindings.cc) both call it.
#pragma once

namespace pf::cli {

int Main(int argc, char** argv);

}  // namespace pf::cli
