// Options shared by several subcommands (config file and overrides, the
// choice of test tracks) and the CLI11 checks they use.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "config/config.h"
#include "track/path.h"
#include "track/path_folder.h"

namespace pf::cli {

// --config FILE and repeatable --set SECTION.KEY=VALUE.
struct ConfigOptions {
  std::string file;
  std::vector<std::string> sets;

  Config Resolve() const { return ResolveConfig(file, sets); }
};
void AddConfigOptions(CLI::App& app, ConfigOptions& o, const std::string& set_example = "vehicle.dt=0.05");

// Which tracks to drive: --tracks N and --first-seed S (test tracks S .. S+N-1),
// --path FILE.csv (one user path) or --paths DIR (every *.csv in DIR); each
// of the last two excludes the others.
struct TrackOptions {
  std::optional<int> tracks;
  std::optional<std::uint64_t> first_seed;
  std::string path_csv;
  std::string paths_dir;
};
void AddTrackOptions(CLI::App& app, TrackOptions& o);

// Puts --tracks / --first-seed into cfg.eval and validates the result, so a
// bad choice fails before any (long) evaluation starts.
void ApplyTrackOptions(const TrackOptions& o, EvalParams& eval);

// The user's path if --path was given, at the waypoint spacing `spacing`
// (path.waypoint_spacing): resampled if it has another (AtWaypointSpacing,
// track/path.h), which one line on stderr says.
std::optional<Path> LoadTrackPath(const TrackOptions& o, double spacing);

// The folder's paths if --paths was given (LoadPathFolder), else none; each
// at `spacing` as above, one line on stderr naming those resampled.
std::vector<NamedPath> LoadTrackPaths(const TrackOptions& o, double spacing);

// Adds a positive integer option limited to [1, hi]; `what` is its help.
CLI::Option* AddCountOption(CLI::App& app, const std::string& name, std::optional<int>& value, int hi,
                            const std::string& what);

// A value in [lo, hi]; first checks that the text is a number at all, so
// that "--tracks ten" says "'ten' is not an integer", not that it is out of
// range. Integers for an integer type, finite decimals for a floating one.
CLI::Validator IntegerIn(long long lo, long long hi);
CLI::Validator NumberIn(double lo, double hi);

// A decimal unsigned 64-bit integer, rejected (not wrapped or saturated) when
// negative or too large: CLI11's own conversion of "-1" to an unsigned type
// wraps around.
extern const CLI::Validator kUnsigned64;

}  // namespace pf::cli
