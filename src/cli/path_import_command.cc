#include "cli/path_import_command.h"

#include <cstdio>
#include <memory>
#include <optional>

#include <CLI/CLI.hpp>

#include "cli/options.h"
#include "track/opendrive.h"

namespace pf::cli {

namespace {

struct PathImportOptions {
  std::string file;
  std::string out;
  std::vector<std::string> roads;
  int lane = 0;
  double from = 0.0, length = 0.0;
  std::optional<double> spacing, max_lateral_accel;
  double speed = 0.0;
  ConfigOptions config;
};

int RunPathImport(const PathImportOptions& o) {
  const Config cfg = o.config.Resolve();
  OdrImportOptions opt;
  opt.roads = o.roads;
  opt.lane = o.lane;
  opt.from = o.from;
  opt.length = o.length;
  opt.spacing = o.spacing.value_or(cfg.path.waypoint_spacing);
  opt.max_lateral_accel = o.max_lateral_accel.value_or(cfg.path.max_lateral_accel);
  opt.max_long_accel = cfg.vehicle.max_accel;
  opt.speed = o.speed;
  if (const std::string err = opt.Validate(); !err.empty()) throw UsageError(err);
  const Path p = ImportOpenDrive(LoadOpenDrive(o.file), opt);
  SavePathCsv(p, o.out);
  std::fprintf(stderr, "pathfollow: wrote %s (%zu waypoints, %.1f m)\n", o.out.c_str(), p.size(), p.length());
  return 0;
}

}  // namespace

Command AddPathImportCommand(CLI::App& root) {
  auto o = std::make_shared<PathImportOptions>();
  CLI::App* path = root.get_subcommand("path");
  CLI::App* app = path->add_subcommand("import", "the path along a lane of an OpenDRIVE map (.xodr), saved as CSV");
  app->add_option("file", o->file, "the OpenDRIVE map")->type_name("ROAD.xodr")->required();
  app->add_option("--out", o->out, "output CSV (x,y,v_ref)")->type_name("FILE.csv")->required();
  app->add_option("--road", o->roads,
                  "road ids in driving order, each linked to the next (default: the first road of the file)")
      ->type_name("ID,...")
      ->delimiter(',');
  app->add_option("--lane", o->lane,
                  "lane id in the first road; negative: right of the reference line, driven in the road's direction "
                  "(default: the rightmost driving lane in the road's direction)")
      ->type_name("ID")
      ->check(IntegerIn(-1000, 1000));
  app->add_option("--from", o->from, "[m] start, arc length along the lane centre (default 0)")
      ->type_name("S")
      ->check(NumberIn(0.0, 1e6));
  app->add_option("--length", o->length, "[m] length of the path (default: to the end of the last road)")
      ->type_name("L")
      ->check(NumberIn(0.0, 1e6));
  app->add_option("--spacing", o->spacing, "[m] waypoint spacing (default: path.waypoint_spacing)")->type_name("M");
  app->add_option("--max-lateral-accel", o->max_lateral_accel,
                  "[m/s^2] v_ref capped by sqrt(A / curvature), reachable with vehicle.max_accel; 0: no cap "
                  "(default: path.max_lateral_accel)")
      ->type_name("A");
  app->add_option("--speed", o->speed, "[m/s] this v_ref everywhere instead of the map's speed limits")
      ->type_name("V")
      ->check(NumberIn(kMinVRef, kMaxVRef));
  AddConfigOptions(*app, o->config, "path.max_lateral_accel=3");
  return {app, [o] { return RunPathImport(*o); }};
}

}  // namespace pf::cli
