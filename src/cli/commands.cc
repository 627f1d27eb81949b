#include "cli/commands.h"

#include <cstdio>
#include <iostream>
#include <memory>

#include "agent/policy.h"
#include "cli/args.h"
#include "cli/robustness_command.h"
#include "common/error.h"
#include "common/io.h"
#include "config/config.h"
#include "config/controller_factory.h"
#include "eval/evaluate.h"
#include "eval/results_io.h"
#include "report/report.h"
#include "report/summary.h"
#include "track/path.h"

namespace pf::cli {

namespace {

const Args::Option kConfigOpt{"config", "FILE", "TOML config file (see `pathfollow config`)"};
const Args::Option kSetOpt{"set", "SECTION.KEY=VALUE", "override one setting, e.g. vehicle.dt=0.05", true};

// Parses; prints help and returns true if --help was given.
bool ParseOrHelp(Args& args, int argc, char** argv, int first) {
  args.Parse(argc, argv, first);
  if (args.help()) {
    std::fputs(args.HelpText().c_str(), stdout);
    return true;
  }
  return false;
}

Config ConfigFromArgs(const Args& args) { return ResolveConfig(args.Get("config"), args.GetAll("set")); }

void SaveConfig(const Config& cfg, const std::string& dir) {
  MakeDirs(dir);
  WriteFileAtomic(dir + "/config.toml", ConfigToToml(cfg));
}

}  // namespace

std::unique_ptr<Controller> MakeControllerOrPolicy(const std::string& name, const std::string& policy_file,
                                                   const Config& cfg) {
  if (policy_file.empty()) return MakeController(name, cfg);
  auto policy = std::make_unique<PolicyController>(policy_file);
  const VehicleParams& pv = policy->settings().vehicle;
  if (pv.dt != cfg.vehicle.dt || pv.max_steer_deg != cfg.vehicle.max_steer_deg ||
      pv.max_accel != cfg.vehicle.max_accel || pv.wheelbase != cfg.vehicle.wheelbase ||
      pv.max_steer_rate_deg != cfg.vehicle.max_steer_rate_deg)
    std::fprintf(stderr, "pathfollow: warning: %s was trained on another vehicle than the one configured\n",
                 policy_file.c_str());
  return policy;
}

int Compare(int argc, char** argv) {
  Args args("pathfollow compare [--controllers A,B,...] [--policy FILE] [--tracks N] [--out DIR] "
            "[--config FILE] [--set K=V]...",
            {{"controllers", "A,B,...", "controllers to compare (default: all classical ones)"},
             {"policy", "FILE", "also evaluate this trained policy"},
             {"tracks", "N", "number of test tracks (default: eval.tracks = 10)"},
             {"out", "DIR", "output folder (default: runs/compare)"},
             kConfigOpt,
             kSetOpt});
  if (ParseOrHelp(args, argc, argv, 2)) return 0;
  Config cfg = ConfigFromArgs(args);
  cfg.eval.tracks = static_cast<int>(args.GetInt("tracks", cfg.eval.tracks, 1, 10000));
  std::vector<std::string> names;
  if (args.Has("controllers")) {
    std::string list = args.Get("controllers");
    std::size_t start = 0;
    while (start <= list.size()) {
      const std::size_t comma = list.find(',', start);
      const std::string n = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      if (!n.empty()) names.push_back(n);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  } else {
    names = ControllerNames();
  }
  const std::string out = args.Get("out", "runs/compare");
  std::vector<EvalResult> results;
  PathFollowEnv env = MakeEnv(cfg);
  auto run = [&](std::unique_ptr<Controller> c) {
    std::fprintf(stderr, "pathfollow: evaluating %s on %d tracks\n", c->name().c_str(), cfg.eval.tracks);
    EvalResult r = EvaluateOnSeeds(*c, env, cfg.eval, true);
    WriteEvalResults(r, out + "/" + r.controller);
    results.push_back(std::move(r));
  };
  for (const std::string& n : names) run(MakeController(n, cfg));
  if (args.Has("policy")) run(MakeControllerOrPolicy("", args.Get("policy"), cfg));
  const std::string table = ComparisonMarkdown(results);
  WriteFileAtomic(out + "/comparison.md", table);
  WriteFileAtomic(out + "/comparison.json", ComparisonJson(results));
  SaveConfig(cfg, out);
  std::fputs(table.c_str(), stdout);
  return 0;
}

int Eval(int argc, char** argv) {
  Args args("pathfollow eval (--controller NAME | --policy FILE) [--tracks N] [--first-seed S | --path FILE.csv] "
            "[--out DIR] [--config FILE] [--set K=V]...",
            {{"controller", "NAME", "classical controller: pure_pursuit, stanley, mpc"},
             {"policy", "FILE", "a trained policy file (.safetensors)"},
             {"tracks", "N", "number of test tracks (default: eval.tracks = 10)"},
             {"first-seed", "S", "seed of the first test track (default: eval.first_seed = 1e12)"},
             {"path", "FILE.csv", "drive this path (x,y,v_ref CSV) instead of the test tracks"},
             {"out", "DIR", "output folder (default: runs/eval-NAME)"},
             {"quiet", "", "do not print the table"},
             kConfigOpt,
             kSetOpt});
  if (ParseOrHelp(args, argc, argv, 2)) return 0;
  if (!args.positional().empty()) throw Error("eval: unexpected argument '" + args.positional()[0] + "'");
  if (args.Has("controller") == args.Has("policy")) throw Error("eval: give exactly one of --controller or --policy");
  if (args.Has("path") && (args.Has("tracks") || args.Has("first-seed")))
    throw Error("eval: --path drives one given path; it cannot be combined with --tracks or --first-seed");
  Config cfg = ConfigFromArgs(args);
  cfg.eval.tracks = static_cast<int>(args.GetInt("tracks", cfg.eval.tracks, 1, 10000));
  cfg.eval.first_seed = args.GetU64("first-seed", cfg.eval.first_seed);
  if (const std::string err = cfg.eval.Validate(); !err.empty()) throw Error(err);

  std::unique_ptr<Controller> controller = MakeControllerOrPolicy(args.Get("controller"), args.Get("policy"), cfg);
  PathFollowEnv env = MakeEnv(cfg);
  EvalResult result = args.Has("path")
                          ? EvaluateOnPath(*controller, env, LoadPathCsv(args.Get("path")), true)
                          : EvaluateOnSeeds(*controller, env, cfg.eval, true);
  const std::string out = args.Get("out", "runs/eval-" + controller->name());
  WriteEvalResults(result, out);
  SaveConfig(cfg, out);
  if (!args.Has("quiet")) std::fputs(ResultsMarkdown(result).c_str(), stdout);
  std::fprintf(stderr, "pathfollow: wrote %s/results.{json,md,csv}, %zu track logs, config.toml\n", out.c_str(),
               result.tracks.size());
  return 0;
}

int PathCmd(int argc, char** argv) {
  if (argc < 3 || std::string(argv[2]) != "generate") {
    if (argc >= 3 && (std::string(argv[2]) == "--help" || std::string(argv[2]) == "-h")) {
      std::puts("usage: pathfollow path generate --seed N --out FILE.csv [--config FILE] [--set K=V]...");
      return 0;
    }
    throw Error("path: expected 'pathfollow path generate --seed N --out FILE.csv'");
  }
  Args args("pathfollow path generate --seed N --out FILE.csv [--config FILE] [--set K=V]...",
            {{"seed", "N", "path seed (test tracks are 1000000000000 + k)"},
             {"out", "FILE.csv", "output CSV (x,y,v_ref)"},
             kConfigOpt,
             kSetOpt});
  if (ParseOrHelp(args, argc, argv, 3)) return 0;
  if (!args.Has("seed")) throw Error("path generate: --seed is required");
  if (!args.Has("out")) throw Error("path generate: --out is required");
  const Config cfg = ConfigFromArgs(args);
  const Path p = GeneratePath(args.GetU64("seed", 0), cfg.path, cfg.vehicle);
  SavePathCsv(p, args.Get("out"));
  std::fprintf(stderr, "pathfollow: wrote %s (%zu waypoints, %.1f m)\n", args.Get("out").c_str(), p.size(), p.length());
  return 0;
}

int Report(int argc, char** argv) {
  Args args("pathfollow report RUN [--track K]  (writes RUN/report.html and RUN/figures/*.svg)",
            {{"track", "K", "test track shown as the paper's Figure 4 (default 6)"}});
  if (ParseOrHelp(args, argc, argv, 2)) return 0;
  if (args.positional().size() != 1) throw Error("report: expected one run folder, e.g. pathfollow report runs/default");
  ReportOptions o;
  o.run_dir = args.positional()[0];
  o.figure_track = static_cast<int>(args.GetInt("track", 6, 1, 10000));
  std::fprintf(stderr, "pathfollow: wrote %s\n", WriteReport(o).c_str());
  return 0;
}

int Summarize(int argc, char** argv) {
  Args args("pathfollow summarize RUN [RUN...] [--eval NAME] [--out FILE.md]  (one table over runs: mean and spread)",
            {{"eval", "NAME", "the evaluation folder inside each run (default: eval, the selected policy)"},
             {"out", "FILE.md", "also write the table there (and FILE.json beside it)"}});
  if (ParseOrHelp(args, argc, argv, 2)) return 0;
  if (args.positional().empty()) throw Error("summarize: expected run folders, e.g. pathfollow summarize runs/s0 runs/s1");
  std::vector<RunSummary> runs;
  const std::string eval_dir = args.Has("eval") ? args.Get("eval") : "eval";
  if (eval_dir.empty() || eval_dir.find("..") != std::string::npos)
    throw Error("summarize: --eval " + eval_dir + ": expected a folder name inside the run, e.g. eval_last");
  for (const std::string& dir : args.positional()) runs.push_back(SummarizeRun(dir, TableOneBar{}, eval_dir));
  const std::string md = SummaryMarkdown(runs);
  std::fputs(md.c_str(), stdout);
  if (args.Has("out")) {
    const std::string out = args.Get("out");
    const std::size_t dot = out.rfind('.');
    const std::size_t slash = out.rfind('/');
    const std::string stem = (dot != std::string::npos && (slash == std::string::npos || dot > slash)) ? out.substr(0, dot) : out;
    if (slash != std::string::npos) MakeDirs(out.substr(0, slash));
    WriteFileAtomic(out, md);
    WriteFileAtomic(stem + ".json", SummaryJson(runs));
  }
  return 0;
}

int ConfigCmd(int argc, char** argv) {
  Args args("pathfollow config [--config FILE] [--set K=V]...  (prints the resolved config as TOML)",
            {kConfigOpt, kSetOpt});
  if (ParseOrHelp(args, argc, argv, 2)) return 0;
  std::fputs(ConfigToToml(ConfigFromArgs(args)).c_str(), stdout);
  return 0;
}

int Robustness(int argc, char** argv) {
  Args args("pathfollow robustness [--policy FILE]... [--conditions FILE] [--tracks N] [--first-seed S] "
            "[--threads N] [--out DIR] [--config FILE] [--set K=V]...",
            {{"policy", "FILE", "also drive this policy (repeatable)", true},
             {"conditions", "FILE", "TOML file of [[condition]] tables (default: the built-in grid)"},
             {"tracks", "N", "test tracks per condition (default 10)"},
             {"first-seed", "S", "seed of the first test track (default 1e12)"},
             {"threads", "N", "worker threads (default 2; results do not depend on it)"},
             {"out", "DIR", "output folder (default: runs/robustness)"},
             kConfigOpt,
             kSetOpt});
  if (ParseOrHelp(args, argc, argv, 2)) return 0;
  RobustnessOptions o;
  o.policies = args.GetAll("policy");
  o.conditions_file = args.Get("conditions");
  o.tracks = static_cast<int>(args.GetInt("tracks", 10, 1, 10000));
  o.first_seed = args.GetU64("first-seed", o.first_seed);
  o.threads = static_cast<int>(args.GetInt("threads", 2, 1, 64));
  o.out = args.Get("out", o.out);
  o.config_file = args.Get("config");
  o.overrides = args.GetAll("set");
  return RunRobustnessCommand(o);
}

}  // namespace pf::cli
