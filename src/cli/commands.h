// The CLI subcommands; each parses its own options (argv[2..]) and returns
// the process exit status. Errors are thrown as pf::Error.
#pragma once

namespace pf::cli {

int Eval(int argc, char** argv);
int Compare(int argc, char** argv);
int Train(int argc, char** argv);
int Report(int argc, char** argv);
int Summarize(int argc, char** argv);
int PathCmd(int argc, char** argv);
int ConfigCmd(int argc, char** argv);
int Robustness(int argc, char** argv);

}  // namespace pf::cli

#include <memory>
#include <string>

#include "config/config.h"
#include "control/controller.h"

namespace pf::cli {

// A classical controller by name, or (if policy_file is given) the learned policy.
std::unique_ptr<Controller> MakeControllerOrPolicy(const std::string& name, const std::string& policy_file,
                                                   const Config& cfg);

}  // namespace pf::cli
