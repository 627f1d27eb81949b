// The CLI subcommands. Each Add*Command declares one subcommand and its
// options on the root CLI11 app and returns how to run it once the command
// line has been parsed; the run step returns the process exit status and
// reports failures of the core by throwing pf::Error.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "study/describe.h"
#include "common/error.h"
#include "config/config.h"
#include "control/controller.h"
#include "eval/provenance.h"

namespace CLI {
class App;
}

namespace pf::cli {

// A wrong combination of options that CLI11 cannot express (found after
// parsing); main exits with 2 for it, like for CLI11's own parse errors.
class UsageError : public Error {
 public:
  using Error::Error;
};

struct Command {
  CLI::App* app;            // owned by the root app
  std::function<int()> run;  // valid after a successful parse of `app`
};

Command AddEvalCommand(CLI::App& root);
Command AddCompareCommand(CLI::App& root);
Command AddTrainCommand(CLI::App& root);
Command AddReportCommand(CLI::App& root);
Command AddRenderCommand(CLI::App& root);
Command AddSummarizeCommand(CLI::App& root);
Command AddPathGenerateCommand(CLI::App& root);  // `path generate`; `path` alone is a usage error
Command AddConfigCommand(CLI::App& root);

// The command line of this process, recorded by main for the provenance of
// results files (eval/provenance.h).
void RecordCommandLine(int argc, const char* const* argv);
// The line recorded above (empty if none was).
const std::string& RecordedCommandLine();

// DescribeEvaluation plus this binary's version and command line.
Provenance EvaluationProvenance(const Config& cfg, const std::string& controller_name,
                                const std::string& policy_file, const std::string& path_file);

// One line for --version: whether this build reproduces the shipped
// results (models/*/eval/results.json) to the last bit, from their recorded
// arithmetic fingerprint.
std::string ShippedResultsLine();

// Prints one line on stderr if the results.json of the eval/ folder beside
// `policy_file` (a shipped model's or a run's) was written by a build with
// another arithmetic fingerprint than this one's.
void NoteIfResultsNotReproduced(const std::string& policy_file);

// A classical controller by name, or (if policy_file is given) the learned
// policy (noting, as above, whether its committed results are reproduced).
std::unique_ptr<Controller> MakeControllerOrPolicy(const std::string& name, const std::string& policy_file,
                                                   const Config& cfg);

// The same under the runtime monitor of cfg.shield (control/shield.h) if
// `shield`; warns when a policy's file holds no observation statistics.
std::unique_ptr<Controller> MakeDriver(const std::string& name, const std::string& policy_file, const Config& cfg,
                                       bool shield);

// Writes the resolved config as DIR/config.toml (atomically, DIR made if
// missing), so that every result folder says how it was made.
void SaveConfig(const Config& cfg, const std::string& dir);

// The output folder of a command: `out` if the user gave --out (always
// written), else `default_dir`, which every run of the command without --out
// shares and which is therefore only overwritten with --force: if it already
// holds `completion_file` (the file a finished run writes last), a one-line
// error says so.
std::string OutputFolderOf(const std::string& out, const std::string& default_dir,
                           const std::string& completion_file, bool force);

// Adds --out DIR and --force (which excludes --out) to a subcommand whose
// output goes to `default_dir` without --out.
void AddOutAndForce(CLI::App& app, std::string& out, bool& force, const std::string& default_dir);

// Adds --shield to a subcommand; `what` says what it wraps.
void AddShieldFlag(CLI::App& app, bool& shield, const std::string& what);

}  // namespace pf::cli
