// pathfollow: the command-line front end (cli/entry.h). Every subcommand is
// a thin layer over the core library.
#include "cli/entry.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <functional>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "cli/domain_command.h"
#include "cli/falsify_command.h"
#include "cli/obs_stats_command.h"
#include "cli/path_import_command.h"
#include "cli/estimator_command.h"
#include "cli/robustness_command.h"
#include "cli/sweep_command.h"
#include "common/arithmetic.h"
#include "common/error.h"
#include "common/one_line.h"
#include "common/suggest.h"

namespace {

constexpr int kUsageErrorExit = 2;

// CLI11's help lists every exclusion beside the option ("Excludes: --path"),
// which crowds the columns; the help texts say it in words instead.
class HelpFormatter : public CLI::Formatter {
 public:
  std::string make_option_opts(const CLI::Option* opt) const override {
    std::string out;
    if (opt->get_type_size() != 0 && !opt->get_type_name().empty()) out += " " + get_label(opt->get_type_name());
    if (opt->get_required()) out += " " + get_label("REQUIRED");
    return out;
  }
};

// " (did you mean X?)" for a small typo or an abbreviation, else "". CLI11
// 2.1 makes no suggestions of its own.
std::string Suggestion(const std::string& word, const std::vector<std::string>& candidates) {
  return pf::DidYouMean(word, candidates);
}

std::vector<std::string> SubcommandNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    names.push_back(sub->get_name());
  return names;
}

std::vector<std::string> LongOptionNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* opt : app.get_options())
    for (const std::string& n : opt->get_lnames()) names.push_back("--" + n);
  return names;
}

std::string Join(const std::vector<std::string>& words, const std::string& sep) {
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : sep) + w;
  return out;
}

// The root and each subcommand given on the command line, outermost first.
std::vector<const CLI::App*> GivenCommandChain(const CLI::App& root) {
  std::vector<const CLI::App*> chain{&root};
  while (!chain.back()->get_subcommands().empty()) chain.push_back(chain.back()->get_subcommands().front());
  return chain;
}

std::string CommandPath(const std::vector<const CLI::App*>& chain, std::size_t depth) {
  std::vector<std::string> names;
  for (std::size_t i = 1; i <= depth; ++i) names.push_back(chain[i]->get_name());
  return Join(names, " ");
}

// What went wrong, in one line. Arguments nobody recognised come first: a
// mistyped option often also makes a required option look missing, and the
// typo is the one to report.
std::string UsageProblem(const CLI::App& root, const CLI::ParseError* error, std::string* command) {
  const std::vector<const CLI::App*> chain = GivenCommandChain(root);
  for (std::size_t depth = 0; depth < chain.size(); ++depth) {
    const CLI::App& app = *chain[depth];
    const std::vector<std::string> extras = app.remaining();
    if (extras.empty()) continue;
    *command = CommandPath(chain, depth);
    const std::string& word = extras.front();
    if (word.rfind("-", 0) == 0) {
      const std::string name = word.substr(0, word.find('='));
      return "unknown option " + name + Suggestion(name, LongOptionNames(app));
    }
    if (!SubcommandNames(app).empty()) {
      const bool is_root = depth == 0;
      return std::string(is_root ? "unknown command '" : "unknown subcommand '") + word + "'" +
             Suggestion(word, SubcommandNames(app));
    }
    return "unexpected argument '" + word + "'";
  }
  const CLI::App& deepest = *chain.back();
  *command = CommandPath(chain, chain.size() - 1);
  if (deepest.get_require_subcommand_min() > 0 && deepest.get_subcommands().empty())
    return std::string(chain.size() == 1 ? "a command is required: " : "a subcommand is required: ") +
           Join(SubcommandNames(deepest), ", ");
  std::string message = error ? error->what() : "invalid command line";
  std::replace(message.begin(), message.end(), '\n', ' ');
  return message;
}

int ReportUsageError(const CLI::App& root, const CLI::ParseError* error) {
  std::string command;
  const std::string problem = UsageProblem(root, error, &command);
  const std::string where = command.empty() ? "" : command + ": ";
  const std::string help = command.empty() ? "pathfollow --help" : "pathfollow " + command + " --help";
  std::fprintf(stderr, "pathfollow: %s%s (see %s)\n", where.c_str(), problem.c_str(), help.c_str());
  return kUsageErrorExit;
}

bool HasUnrecognisedArguments(const CLI::App& root) {
  for (const CLI::App* app : GivenCommandChain(root))
    if (!app->remaining().empty()) return true;
  return false;
}

// Unrecognised arguments are collected instead of thrown, so the error can
// name them and suggest a correction (see UsageProblem).
void CollectUnrecognisedArguments(CLI::App& app) {
  app.allow_extras();
  for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    CollectUnrecognisedArguments(*sub);
}

int ParseAndRun(int argc, char** argv) {
  pf::cli::RecordCommandLine(argc, argv);
  CLI::App root("pathfollow: DDPG path following and classical controllers on a kinematic bicycle", "pathfollow");
  auto formatter = std::make_shared<HelpFormatter>();
  formatter->label("Usage", "usage");
  root.formatter(formatter);  // subcommands added below inherit it
  // The version, and the arithmetic that decides this build's numbers
  // (common/arithmetic.h): whether it reproduces the shipped results.
  // Made only when asked for: the fingerprint costs a computation no other
  // command needs at start-up.
  root.set_version_flag(
      "--version",
      std::function<std::string()>([] {
        return "pathfollow " PATHFOLLOW_VERSION "\narithmetic: " + pf::ArithmeticLine(pf::ThisBuildArithmetic()) +
               "\n" + pf::cli::ShippedResultsLine();
      }),
      "print the version and the build's arithmetic, and exit");
  root.require_subcommand(1);
  const std::vector<pf::cli::Command> commands = {
      pf::cli::AddEvalCommand(root),      pf::cli::AddCompareCommand(root),      pf::cli::AddTrainCommand(root),
      pf::cli::AddReportCommand(root),    pf::cli::AddSummarizeCommand(root),    pf::cli::AddPathGenerateCommand(root),
      pf::cli::AddPathImportCommand(root),  // after path generate, which makes `path`
      pf::cli::AddConfigCommand(root),    pf::cli::AddRobustnessCommand(root),   pf::cli::AddSweepCommand(root),
      pf::cli::AddRenderCommand(root),    pf::cli::AddFalsifyCommand(root),      pf::cli::AddDomainCommand(root),
      pf::cli::AddObsStatsCommand(root),  pf::cli::AddTrainEstimatorCommand(root)};
  CollectUnrecognisedArguments(root);
  root.footer("pathfollow COMMAND --help prints the options of a command.");  // after the commands: not inherited

  if (argc == 2 && std::strcmp(argv[1], "help") == 0) {
    std::cout << root.help();
    return 0;
  }
  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return root.exit(e, std::cout, std::cerr);  // --help, --version
    return ReportUsageError(root, &e);
  }
  if (HasUnrecognisedArguments(root)) return ReportUsageError(root, nullptr);
  for (const pf::cli::Command& c : commands)
    if (c.app->parsed()) return c.run();
  return ReportUsageError(root, nullptr);  // unreachable: a command is required
}

// Output that never reached its file (a full disk, a closed pipe) must not
// look like success to a script redirecting stdout.
int CheckStdoutWritten(int status) {
  std::cout.flush();
  const bool failed = !std::cout || std::fflush(stdout) != 0 || std::ferror(stdout);
  if (!failed) return status;
  std::fprintf(stderr, "pathfollow: cannot write to standard output: %s\n", std::strerror(errno));
  return status == 0 ? 1 : status;
}

}  // namespace

namespace pf::cli {

int Main(int argc, char** argv) {
  // Before anything that may use the instructions this build was compiled
  // for: a one-line error instead of an illegal-instruction crash.
  if (const std::string cpu = pf::CpuSupportError(); !cpu.empty()) {
    std::fprintf(stderr, "pathfollow: %s\n", cpu.c_str());
    return 1;
  }
  int status;
  try {
    status = ParseAndRun(argc, argv);
  } catch (const pf::cli::UsageError& e) {
    std::fprintf(stderr, "pathfollow: %s\n", pf::OneLine(e.what()).c_str());
    status = kUsageErrorExit;
  } catch (const pf::Error& e) {
    std::fprintf(stderr, "pathfollow: %s\n", pf::OneLine(e.what()).c_str());
    status = 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pathfollow: internal error: %s\n", e.what());
    status = 1;
  }
  return CheckStdoutWritten(status);
}

}  // namespace pf::cli
