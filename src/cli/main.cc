// pathfollow: the command-line front end. Every subcommand is a thin layer
// over the core library; any error prints one line "pathfollow: ..." and
// exits with status 1 (2 for usage errors).
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "cli/args.h"
#include "cli/commands.h"
#include "common/error.h"

namespace {

const char* kTopHelp =
    "pathfollow: DDPG path following and classical controllers on a kinematic bicycle\n"
    "\n"
    "usage: pathfollow COMMAND [options]   (pathfollow COMMAND --help for its options)\n"
    "\n"
    "commands:\n"
    "  eval           evaluate a controller or a policy on the test tracks or a path file\n"
    "  compare        evaluate several controllers on the same tracks, one table\n"
    "  train          train a DDPG agent (resumable; Ctrl-C saves a checkpoint)\n"
    "  report         write report.html (Table I vs the paper, figures, config) for a run\n"
    "  summarize      one table over several runs (seeds, ablations): mean and spread\n"
    "  path generate  generate a reference path from a seed and save it as CSV\n"
    "  config         print the default (or resolved) configuration as TOML\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    std::fputs(kTopHelp, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  try {
    if (cmd == "eval") return pf::cli::Eval(argc, argv);
    if (cmd == "compare") return pf::cli::Compare(argc, argv);
    if (cmd == "train") return pf::cli::Train(argc, argv);
    if (cmd == "report") return pf::cli::Report(argc, argv);
    if (cmd == "summarize") return pf::cli::Summarize(argc, argv);
    if (cmd == "path") return pf::cli::PathCmd(argc, argv);
    if (cmd == "config") return pf::cli::ConfigCmd(argc, argv);
    if (cmd == "robustness") return pf::cli::Robustness(argc, argv);
    std::fprintf(stderr, "pathfollow: unknown command '%s' (see pathfollow --help)\n", cmd.c_str());
    return 2;
  } catch (const pf::Error& e) {
    std::fprintf(stderr, "pathfollow: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pathfollow: internal error: %s\n", e.what());
    return 1;
  }
}
