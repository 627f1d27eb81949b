#include "cli/options.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "cli/commands.h"
#include "common/error.h"
#include "common/one_line.h"
#include "eval/evaluate.h"

namespace pf::cli {

const CLI::Validator kUnsigned64(
    [](std::string& s) -> std::string {
      if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
        return "'" + s + "' is not a non-negative decimal integer";
      errno = 0;
      std::strtoull(s.c_str(), nullptr, 10);
      if (errno == ERANGE) return s + " is larger than 2^64 - 1";
      return {};
    },
    "", "UINT64");

CLI::Validator IntegerIn(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        const std::size_t b = s.find_first_not_of(' ');
        const bool digits = b != std::string::npos &&
                            s.find_first_not_of("0123456789", b + (s[b] == '-' || s[b] == '+' ? 1 : 0)) ==
                                std::string::npos &&
                            s.size() > b + (s[b] == '-' || s[b] == '+' ? 1 : 0);
        if (!digits) return "'" + s + "' is not an integer";
        errno = 0;
        const long long v = std::strtoll(s.c_str(), nullptr, 10);
        if (errno == ERANGE || v < lo || v > hi)
          return s + " is out of range: " + std::to_string(lo) + ".." + std::to_string(hi);
        return {};
      },
      "", "");
}

CLI::Validator NumberIn(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || end == s.c_str() || *end != '\0' || std::isnan(v) || std::isinf(v))
          return "'" + s + "' is not a number";
        if (v < lo || v > hi) {
          std::ostringstream range;
          range << lo << ".." << hi;
          return s + " is out of range: " + range.str();
        }
        return {};
      },
      "", "");
}

namespace {

// Seeds below kTestSeedBase are training seeds; evaluating on them would
// report numbers on tracks the agent has seen. Checked after kUnsigned64
// (CLI11 stops at the first failing check), so the value is a number.
const CLI::Validator kTestSeed(
    [](std::string& s) -> std::string {
      if (std::strtoull(s.c_str(), nullptr, 10) >= kTestSeedBase) return {};
      return s + " is a training seed; test seeds are >= " + std::to_string(kTestSeedBase);
    },
    "", "TEST_SEED");

}  // namespace

void AddConfigOptions(CLI::App& app, ConfigOptions& o, const std::string& set_example) {
  app.add_option("--config", o.file, "TOML config file (see `pathfollow config`)")->type_name("FILE");
  // One value per --set, so a following positional argument is not swallowed.
  app.add_option("--set", o.sets, "override one setting, e.g. " + set_example + " (repeatable)")
      ->type_name("SECTION.KEY=VALUE")
      ->allow_extra_args(false);
}

CLI::Option* AddCountOption(CLI::App& app, const std::string& name, std::optional<int>& value, int hi,
                            const std::string& what) {
  return app.add_option_function<int>(name, [&value](const int& v) { value = v; }, what)
      ->type_name("N")
      ->check(IntegerIn(1, hi));
}

void AddTrackOptions(CLI::App& app, TrackOptions& o) {
  CLI::Option* tracks = AddCountOption(app, "--tracks", o.tracks, 10000,
                                       "number of test tracks, 1..10000 (default: eval.tracks = 10)");
  CLI::Option* first_seed =
      app.add_option_function<std::uint64_t>(
             "--first-seed", [&o](const std::uint64_t& v) { o.first_seed = v; },
             "seed of the first test track, >= 1e12 (default: eval.first_seed = 1e12)")
          ->type_name("S")
          ->check(kUnsigned64)
          ->check(kTestSeed);
  CLI::Option* path =
      app.add_option("--path", o.path_csv,
                     "drive this path (x,y,v_ref CSV) instead of the test tracks (not with --tracks, --first-seed)")
          ->type_name("FILE.csv")
          ->excludes(tracks)
          ->excludes(first_seed);
  app.add_option("--paths", o.paths_dir,
                 "drive every *.csv path in DIR, in file-name order, instead of the test tracks (not with "
                 "--tracks, --first-seed, --path)")
      ->type_name("DIR")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string { return s.empty() ? "expected a folder of x,y,v_ref CSV files" : ""; },
          "", "DIR"))
      ->excludes(tracks)
      ->excludes(first_seed)
      ->excludes(path);
}

void ApplyTrackOptions(const TrackOptions& o, EvalParams& eval) {
  if (o.tracks) eval.tracks = *o.tracks;
  if (o.first_seed) eval.first_seed = *o.first_seed;
  // The core's rules (EvalParams::Validate: ranges, no seed past 2^64 - 1);
  // a value from --first-seed is a usage error.
  if (const std::string err = eval.Validate(); !err.empty()) {
    if (o.first_seed) throw UsageError("--first-seed: " + err);
    throw Error(err);
  }
}

namespace {

std::string Metres(double m) {
  std::ostringstream o;
  o << std::setprecision(3) << m << " m";
  return o.str();
}

std::string WhyResampled(double spacing) {
  return "resampled to waypoints every " + Metres(spacing) +
         " of arc length (path.waypoint_spacing: the policies read the waypoints ahead by index; docs/environment.md)";
}

}  // namespace

std::optional<Path> LoadTrackPath(const TrackOptions& o, double spacing) {
  if (o.path_csv.empty()) return std::nullopt;
  SpacedPath p = AtWaypointSpacing(LoadPathCsv(o.path_csv), spacing);
  if (p.resampled)
    std::fprintf(stderr, "pathfollow: %s: waypoints %s apart (median), %s\n", OneLine(o.path_csv).c_str(),
                 Metres(p.median_spacing).c_str(), WhyResampled(spacing).c_str());
  return std::move(p.path);
}

std::vector<NamedPath> LoadTrackPaths(const TrackOptions& o, double spacing) {
  if (o.paths_dir.empty()) return {};
  std::vector<NamedPath> paths = LoadPathFolder(o.paths_dir);
  std::vector<std::string> resampled;
  for (NamedPath& p : paths) {
    SpacedPath sp = AtWaypointSpacing(p.path, spacing);
    if (!sp.resampled) continue;
    resampled.push_back(p.name);
    p.path = std::move(sp.path);
  }
  if (!resampled.empty()) {
    std::string names;
    for (std::size_t i = 0; i < resampled.size() && i < 3; ++i) names += (i ? ", " : "") + resampled[i];
    if (resampled.size() > 3) names += ", ...";
    std::fprintf(stderr, "pathfollow: %zu of %zu paths in %s (%s) %s\n", resampled.size(), paths.size(),
                 OneLine(o.paths_dir).c_str(), OneLine(names).c_str(), WhyResampled(spacing).c_str());
  }
  return paths;
}

}  // namespace pf::cli
