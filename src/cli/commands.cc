#include "study/describe.h"
#include "cli/commands.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "agent/adaptive_mpc.h"
#include "agent/policy.h"
#include "cli/options.h"
#include "cli/sweep_command.h"
#include "common/arithmetic.h"
#include "common/console_text.h"
#include "common/error.h"
#include "common/io.h"
#include "common/progress_eta.h"
#include "common/run_lock.h"
#include "config/config.h"
#include "config/controller_factory.h"
#include "control/shield.h"
#include "eval/evaluate.h"
#include "eval/results_io.h"
#include "report/render.h"
#include "report/report.h"
#include "report/summary.h"
#include "sweep/plan.h"
#include "track/path.h"

namespace pf::cli {

namespace {

// The registry's names, for help texts ("pure_pursuit, stanley, mpc").
std::string RegisteredControllers() {
  std::string names;
  for (const std::string& n : ControllerNames()) names += (names.empty() ? "" : ", ") + n;
  return names;
}


// The tracks TrackOptions chose, loaded: a user path, a folder's paths or
// (neither) the test tracks of cfg.eval.
struct ChosenTracks {
  std::optional<Path> user_path;
  std::vector<NamedPath> folder_paths;
};

ChosenTracks LoadChosenTracks(const TrackOptions& o, double spacing) {
  return {LoadTrackPath(o, spacing), LoadTrackPaths(o, spacing)};
}

EvalResult EvaluateOnChosenTracks(Controller& c, PathFollowEnv& env, const EvalParams& eval,
                                  const ChosenTracks& chosen) {
  if (chosen.user_path) return EvaluateOnPath(c, env, *chosen.user_path, true);
  if (!chosen.folder_paths.empty()) return EvaluateOnPaths(c, env, chosen.folder_paths, true);
  return EvaluateOnSeeds(c, env, eval, true);
}

std::string TracksDescription(const EvalParams& eval, const TrackOptions& o, const ChosenTracks& chosen) {
  if (!o.path_csv.empty()) return o.path_csv;
  if (!chosen.folder_paths.empty())
    return std::to_string(chosen.folder_paths.size()) + (chosen.folder_paths.size() == 1 ? " path in " : " paths in ") +
           o.paths_dir;
  return std::to_string(eval.tracks) + (eval.tracks == 1 ? " test track" : " test tracks");
}

// EvaluationProvenance of what TrackOptions chose.
Provenance ChosenTracksProvenance(const Config& cfg, const std::string& controller_name,
                                  const std::string& policy_file, const TrackOptions& o, const ChosenTracks& chosen) {
  Provenance p = EvaluationProvenance(cfg, controller_name, policy_file, o.path_csv);
  if (!chosen.folder_paths.empty()) DescribePathFolder(o.paths_dir, chosen.folder_paths, &p);
  return p;
}

}  // namespace

namespace {
std::string& CommandLineStore() {
  static std::string line;
  return line;
}
}  // namespace

void RecordCommandLine(int argc, const char* const* argv) { CommandLineStore() = QuotedCommandLine(argc, argv); }
const std::string& RecordedCommandLine() { return CommandLineStore(); }

Provenance EvaluationProvenance(const Config& cfg, const std::string& controller_name,
                                const std::string& policy_file, const std::string& path_file) {
  Provenance p = DescribeEvaluation(cfg, controller_name, policy_file, path_file);
  p.version = PATHFOLLOW_VERSION;
  p.command_line = RecordedCommandLine();
  return p;
}

std::string ShippedResultsLine() {
  const std::string shipped = PATHFOLLOW_SHIPPED_FINGERPRINT;
  if (shipped.empty()) return "shipped results: their arithmetic is not recorded";
  if (shipped == ThisBuildArithmetic().fingerprint)
    return "shipped results (models/*/eval): this build reproduces them to the last bit";
  return "shipped results (models/*/eval): written with " PATHFOLLOW_SHIPPED_ISA " (fingerprint " + shipped +
         "); this build computes other bits, so its numbers differ from them (docs/arithmetic.md)";
}

void NoteIfResultsNotReproduced(const std::string& policy_file) {
  const std::string results = (std::filesystem::path(policy_file).parent_path() / "eval" / "results.json").string();
  if (!FileExists(results)) return;
  const std::optional<BuildArithmetic> recorded = RecordedArithmetic(ReadFile(results));
  // Not a results file of this project's, or one from before the record: nothing to compare with.
  if (!recorded || recorded->fingerprint == ThisBuildArithmetic().fingerprint) return;
  std::fprintf(stderr,
               "pathfollow: note: %s was written by a build with other arithmetic (%s, fingerprint %s; this "
               "build: %s), so the numbers differ from it (docs/arithmetic.md)\n",
               results.c_str(), recorded->isa.c_str(), recorded->fingerprint.c_str(),
               ArithmeticLine(ThisBuildArithmetic()).c_str());
}

std::unique_ptr<Controller> MakeControllerOrPolicy(const std::string& name, const std::string& policy_file,
                                                   const Config& cfg) {
  if (policy_file.empty()) return MakeController(name, cfg);
  NoteIfResultsNotReproduced(policy_file);
  std::unique_ptr<Controller> learned = LoadLearnedController(policy_file, cfg.policy);
  const auto* policy = dynamic_cast<const PolicyController*>(learned.get());
  if (!policy) return learned;  // an adaptive MPC: the configured vehicle is its nominal one
  const VehicleParams& pv = policy->settings().vehicle;
  if (pv.dt != cfg.vehicle.dt || pv.max_steer_deg != cfg.vehicle.max_steer_deg ||
      pv.max_accel != cfg.vehicle.max_accel || pv.wheelbase != cfg.vehicle.wheelbase ||
      pv.max_steer_rate_deg != cfg.vehicle.max_steer_rate_deg)
    std::fprintf(stderr, "pathfollow: warning: %s was trained on another vehicle than the one configured\n",
                 policy_file.c_str());
  return learned;
}

std::unique_ptr<Controller> MakeDriver(const std::string& name, const std::string& policy_file, const Config& cfg,
                                       bool shield) {
  std::unique_ptr<Controller> c = MakeControllerOrPolicy(name, policy_file, cfg);
  if (!shield) return c;
  std::optional<ObsStats> stats;
  if (const auto* policy = dynamic_cast<const PolicyController*>(c.get())) {
    stats = policy->settings().obs_stats;
    if (!stats && cfg.shield.out_of_distribution)
      std::fprintf(stderr,
                   "pathfollow: warning: %s holds no observation statistics; the shield's out-of-distribution "
                   "check is off\n",
                   policy_file.c_str());
  }
  return MakeShielded(std::move(c), cfg, std::move(stats));
}

void SaveConfig(const Config& cfg, const std::string& dir) {
  MakeDirs(dir);
  WriteFileAtomic(dir + "/config.toml", ConfigToToml(cfg));
}

void AddShieldFlag(CLI::App& app, bool& shield, const std::string& what) {
  app.add_flag("--shield", shield,
               what + " under the runtime monitor: the [shield] fallback takes over when its action is not "
                      "finite, its observation is unlike its training ones or a short prediction leaves the "
                      "envelope (docs/safety.md)");
}

// ---- compare ----

struct CompareOptions {
  std::vector<std::string> controllers;  // empty: all classical ones
  std::string policy_file;
  bool shield = false;  // also the policy under the shield
  std::string out;  // empty: runs/compare, only overwritten with --force
  bool force = false;
  TrackOptions tracks;
  ConfigOptions config;
};

int RunCompare(const CompareOptions& o) {
  if (o.shield && o.policy_file.empty()) throw UsageError("compare: --shield wraps the --policy; give one");
  Config cfg = o.config.Resolve();
  ApplyTrackOptions(o.tracks, cfg.eval);
  const std::string out = OutputFolderOf(o.out, "runs/compare", "comparison.json", o.force);
  const ChosenTracks chosen = LoadChosenTracks(o.tracks, cfg.path.waypoint_spacing);
  std::vector<std::string> names;
  for (const std::string& n : o.controllers)
    if (!n.empty()) names.push_back(n);  // "a,,b" and a trailing comma are harmless
  if (names.empty()) names = ControllerNames();
  std::vector<EvalResult> results;
  PathFollowEnv env = MakeEnv(cfg);
  std::unique_ptr<ProgressMeter> meter;
  auto run = [&](std::unique_ptr<Controller> c, const std::string& policy_file) {
    std::fprintf(stderr, "pathfollow: [%zu/%zu] evaluating %s on %s · %s\n", results.size() + 1, meter->total(),
                 c->name().c_str(), TracksDescription(cfg.eval, o.tracks, chosen).c_str(), meter->TimeText().c_str());
    EvalResult r = EvaluateOnChosenTracks(*c, env, cfg.eval, chosen);
    r.provenance = ChosenTracksProvenance(cfg, c->name(), policy_file, o.tracks, chosen);
    WriteEvalResults(r, out + "/" + r.controller);
    results.push_back(std::move(r));
    meter->Set(results.size());
  };
  // Built before any evaluation, so an unknown name fails at once.
  std::vector<std::unique_ptr<Controller>> controllers;
  for (const std::string& n : names) controllers.push_back(MakeController(n, cfg));
  if (!o.policy_file.empty()) controllers.push_back(MakeControllerOrPolicy("", o.policy_file, cfg));
  if (o.shield) controllers.push_back(MakeDriver("", o.policy_file, cfg, true));
  const OutputFolderLock lock(out, ClearComparison);
  meter = std::make_unique<ProgressMeter>(controllers.size());
  for (std::size_t i = 0; i < controllers.size(); ++i)
    run(std::move(controllers[i]), i < names.size() ? "" : o.policy_file);
  const std::string table = ComparisonMarkdown(results);
  SaveConfig(cfg, out);
  WriteFileAtomic(out + "/comparison.md", table);
  WriteFileAtomic(out + "/comparison.csv", ComparisonCsv(results));
  WriteFileAtomic(out + "/comparison.json", ComparisonJson(results));  // last: the folder is complete
  PrintDocument(table);
  return 0;
}

Command AddCompareCommand(CLI::App& root) {
  auto o = std::make_shared<CompareOptions>();
  CLI::App* app = root.add_subcommand("compare", "evaluate several controllers on the same tracks, one table");
  app->add_option("--controllers", o->controllers, "controllers to compare (default: all registered ones: " + RegisteredControllers() + ")")
      ->type_name("A,B,...")
      ->delimiter(',')
      ->allow_extra_args(false);
  app->add_option("--policy", o->policy_file, "also evaluate this trained policy")->type_name("FILE");
  AddShieldFlag(*app, o->shield, "also evaluate the --policy");
  AddTrackOptions(*app, o->tracks);
  AddOutAndForce(*app, o->out, o->force, "runs/compare");
  AddConfigOptions(*app, o->config);
  return {app, [o] { return RunCompare(*o); }};
}

std::string OutputFolderOf(const std::string& out, const std::string& default_dir,
                           const std::string& completion_file, bool force) {
  if (!out.empty()) return out;
  if (!force && FileExists(default_dir + "/" + completion_file))
    throw Error(default_dir + " already holds results; pass --out DIR for a new folder or --force to overwrite it");
  return default_dir;
}

void AddOutAndForce(CLI::App& app, std::string& out, bool& force, const std::string& default_dir) {
  CLI::Option* o = app.add_option("--out", out,
                                  "output folder, overwritten if it exists (default: " + default_dir +
                                      ", which is only overwritten with --force)")
                       ->type_name("DIR");
  app.add_flag("--force", force, "without --out: overwrite the results already in " + default_dir)->excludes(o);
}

// ---- eval ----

struct EvalOptions {
  std::string controller;
  std::string policy_file;
  TrackOptions tracks;
  std::string out;  // empty: runs/eval-NAME
  bool force = false;
  bool quiet = false;
  bool shield = false;
  ConfigOptions config;
};

// NAME of runs/eval-NAME: the controller's name; for a policy file the
// name of its folder, with the file's stem unless it is "policy"
// (models/robust/policy.safetensors: "robust"; runs/a/policy_last.safetensors:
// "a-policy_last"), so that two shipped policies do not share a folder.
std::string DefaultEvalName(const EvalOptions& o, const Controller& c) {
  if (o.policy_file.empty()) return c.name();
  const std::filesystem::path file(o.policy_file);
  const std::string folder = std::filesystem::absolute(file).parent_path().filename().string();
  const std::string stem = file.stem().string();
  std::string name = folder.empty() ? stem : stem == "policy" ? folder : folder + "-" + stem;
  if (o.shield) name += "+shield";
  return name;
}

// The default folder is shared by every eval of a controller, so a second
// run would silently replace the first one's results; an explicit --out is
// the user's choice and is always written.
std::string EvalOutputFolder(const EvalOptions& o, const Controller& c) {
  return o.out.empty() ? OutputFolderOf("", "runs/eval-" + DefaultEvalName(o, c), "results.json", o.force) : o.out;
}

int RunEval(const EvalOptions& o) {
  if (o.controller.empty() && o.policy_file.empty()) throw UsageError("eval: give one of --controller or --policy");
  Config cfg = o.config.Resolve();
  ApplyTrackOptions(o.tracks, cfg.eval);
  std::unique_ptr<Controller> controller = MakeDriver(o.controller, o.policy_file, cfg, o.shield);
  const std::string out = EvalOutputFolder(o, *controller);
  const ChosenTracks chosen = LoadChosenTracks(o.tracks, cfg.path.waypoint_spacing);
  const OutputFolderLock lock(out, ClearEvalResults);
  PathFollowEnv env = MakeEnv(cfg);
  EvalResult result = EvaluateOnChosenTracks(*controller, env, cfg.eval, chosen);
  result.provenance = ChosenTracksProvenance(cfg, controller->name(), o.policy_file, o.tracks, chosen);
  SaveConfig(cfg, out);
  WriteEvalResults(result, out);
  if (!o.quiet) PrintDocument(ResultsMarkdown(result));
  std::fprintf(stderr, "pathfollow: wrote %s/results.{json,md,csv}, %zu track logs, config.toml\n", out.c_str(),
               result.tracks.size());
  return 0;
}

Command AddEvalCommand(CLI::App& root) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* app = root.add_subcommand("eval", "evaluate a controller or a policy on the test tracks or a path file");
  CLI::Option* controller =
      app->add_option("--controller", o->controller, "classical controller: " + RegisteredControllers())
          ->type_name("NAME");
  app->add_option("--policy", o->policy_file, "a trained policy file (.safetensors), instead of --controller")
      ->type_name("FILE")
      ->excludes(controller);
  AddTrackOptions(*app, o->tracks);
  AddOutAndForce(*app, o->out, o->force, "runs/eval-NAME");
  app->add_flag("--quiet", o->quiet, "do not print the table");
  AddShieldFlag(*app, o->shield, "drive the controller or policy");
  AddConfigOptions(*app, o->config);
  return {app, [o] { return RunEval(*o); }};
}

// ---- path generate ----

struct PathGenerateOptions {
  std::uint64_t seed = 0;
  std::string out;
  ConfigOptions config;
};

int RunPathGenerate(const PathGenerateOptions& o) {
  const Config cfg = o.config.Resolve();
  const Path p = GeneratePath(o.seed, cfg.path, cfg.vehicle);
  SavePathCsv(p, o.out);
  std::fprintf(stderr, "pathfollow: wrote %s (%zu waypoints, %.1f m)\n", o.out.c_str(), p.size(), p.length());
  return 0;
}

Command AddPathGenerateCommand(CLI::App& root) {
  auto o = std::make_shared<PathGenerateOptions>();
  CLI::App* path = root.add_subcommand("path", "reference paths: pathfollow path generate --seed N --out FILE.csv, or path import ROAD.xodr --out FILE.csv");
  path->require_subcommand(1);
  CLI::App* app = path->add_subcommand("generate", "generate a reference path from a seed and save it as CSV");
  app->add_option("--seed", o->seed, "path seed (test tracks are 1000000000000 + k)")
      ->type_name("N")
      ->check(kUnsigned64)
      ->required();
  app->add_option("--out", o->out, "output CSV (x,y,v_ref)")->type_name("FILE.csv")->required();
  AddConfigOptions(*app, o->config);
  return {app, [o] { return RunPathGenerate(*o); }};
}

// ---- report ----

struct ReportCommandOptions {
  std::string run_dir;
  int figure_track = 6;
  std::string out;
};

int RunReport(const ReportCommandOptions& o) {
  ReportOptions r;
  r.run_dir = o.run_dir;
  r.figure_track = o.figure_track;
  r.out_file = o.out;
  std::fprintf(stderr, "pathfollow: wrote %s\n", WriteReport(r).c_str());
  return 0;
}

Command AddReportCommand(CLI::App& root) {
  auto o = std::make_shared<ReportCommandOptions>();
  CLI::App* app =
      root.add_subcommand("report", "write DIR/report.html and DIR/figures/*.svg for a training run, eval, compare, robustness, "
                                    "domain or falsify folder");
  app->add_option("dir", o->run_dir, "the output folder, e.g. runs/default or runs/compare")->type_name("DIR")->required();
  app->add_option("--track", o->figure_track, "test track shown as the paper's Figure 4 (default 6)")
      ->type_name("K")
      ->check(IntegerIn(1, 10000));
  app->add_option("--out", o->out,
                  "write the page to FILE and its figures to figures/ beside it (needed for a folder with files "
                  "tracked by git, e.g. models/default)")
      ->type_name("FILE.html");
  return {app, [o] { return RunReport(*o); }};
}

// ---- render ----

Command AddRenderCommand(CLI::App& root) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* app = root.add_subcommand(
      "render", "an animation of the car on one track with its look-ahead waypoints (.svg, .gif or .mp4)");
  app->add_option("dir", o->dir, "an eval folder, or a training run with eval/")->type_name("DIR")->required();
  app->add_option("--track", o->track, "which track (default 1)")->type_name("N")->check(IntegerIn(1, 10000));
  app->add_option("--out", o->out, "FILE.svg (animated SVG), FILE.gif or FILE.mp4 (need rsvg-convert and ffmpeg)")
      ->type_name("FILE")
      ->required();
  app->add_option("--fps", o->fps, "frames per second (default 10)")->type_name("F")->check(NumberIn(1.0, 60.0));
  app->add_option("--speed", o->speed, "playback speed, 2 = twice real time (default 1)")
      ->type_name("X")
      ->check(NumberIn(0.1, 100.0));
  app->add_option("--seconds", o->seconds, "only the first S seconds of the drive (default: all)")
      ->type_name("S")
      ->check(NumberIn(0.0, 1e6));
  app->add_option("--view", o->view_m, "width of the view around the car in metres (default 50)")
      ->type_name("M")
      ->check(NumberIn(5.0, 1000.0));
  return {app, [o] {
            const int frames = RenderTrack(*o);
            std::fprintf(stderr, "pathfollow: wrote %s (%d frames)\n", o->out.c_str(), frames);
            return 0;
          }};
}

// ---- summarize ----

struct SummarizeOptions {
  std::vector<std::string> run_dirs;
  std::string eval_dir = "eval";
  std::string out;
};

int RunSummarize(const SummarizeOptions& o) {
  if (o.eval_dir.empty() || o.eval_dir.find("..") != std::string::npos)
    throw UsageError("summarize: --eval " + o.eval_dir + ": expected a folder name inside the run, e.g. eval_last");
  if (o.run_dirs.size() == 1 && IsSweepFolder(o.run_dirs[0])) return RunSummarizeSweep(o.run_dirs[0], o.eval_dir, o.out);
  std::vector<RunSummary> runs;
  for (const std::string& dir : o.run_dirs) runs.push_back(SummarizeRun(dir, TableOneBar{}, o.eval_dir));
  const std::string md = SummaryMarkdown(runs);
  PrintDocument(md);
  if (!o.out.empty()) {
    const std::size_t dot = o.out.rfind('.');
    const std::size_t slash = o.out.rfind('/');
    const bool has_extension = dot != std::string::npos && (slash == std::string::npos || dot > slash);
    const std::string stem = has_extension ? o.out.substr(0, dot) : o.out;
    if (slash != std::string::npos) MakeDirs(o.out.substr(0, slash));
    WriteFileAtomic(o.out, md);
    WriteFileAtomic(stem + ".json", SummaryJson(runs));
  }
  return 0;
}

Command AddSummarizeCommand(CLI::App& root) {
  auto o = std::make_shared<SummarizeOptions>();
  CLI::App* app = root.add_subcommand("summarize", "one table over several runs (seeds, ablations), or per setting of a sweep folder: mean, spread, "
                                      "bootstrap CIs, IQM, curves");
  app->add_option("runs", o->run_dirs, "run folders, e.g. runs/s0 runs/s1, or one sweep folder")->type_name("RUN")->required();
  app->add_option("--eval", o->eval_dir, "the evaluation folder inside each run (default: eval, the selected policy)")
      ->type_name("NAME");
  app->add_option("--out", o->out, "also write the table there (and FILE.json beside it); for a sweep: default DIR/summary/summary.md")->type_name("FILE.md");
  return {app, [o] { return RunSummarize(*o); }};
}

// ---- config ----

int RunConfig(const ConfigOptions& o) {
  std::fputs(ConfigToToml(o.Resolve(), TomlComments::kHelpAndRanges).c_str(), stdout);
  return 0;
}

Command AddConfigCommand(CLI::App& root) {
  auto o = std::make_shared<ConfigOptions>();
  CLI::App* app = root.add_subcommand("config", "print the default (or resolved) configuration as TOML, each setting with its meaning and allowed values");
  AddConfigOptions(*app, *o);
  return {app, [o] { return RunConfig(*o); }};
}

}  // namespace pf::cli
