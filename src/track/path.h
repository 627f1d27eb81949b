// Reference paths (docs/environment.md): generation from a seed, resampling to
// waypoints, CSV load/save, and the polyline projection the environment and
// the controllers use.
//
// A path is a polyline through waypoints, each with a reference speed v_ref.
// Generated paths drive the vehicle model with random requests, so they are
// feasible for it; user paths come from CSV files of `x,y,v_ref` rows.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/range_check.h"
#include "common/rng.h"
#include "sim/vehicle.h"

namespace pf {

// Limits of a usable path (docs/reliability.md): a reference speed a road
// vehicle can hold (0.1 m/s to 100 m/s = 360 km/h; slower paths would make
// episodes of millions of steps), and coordinates within 1000 km of the
// origin (beyond, double precision leaves less than a micrometre per metre
// of path and the projection's arithmetic degrades).
constexpr double kMinVRef = 0.1;           // [m/s]
constexpr double kMaxVRef = 100.0;         // [m/s]
constexpr double kMaxCoordinate = 1e6;     // [m]

struct PathGenParams {
  double length = 400.0;           // [m] driven length of a generated path
  double waypoint_spacing = 1.0;   // [m] arc-length spacing of the waypoints
  double v_avg_min = 3.0;          // [m/s] v_avg ~ U(v_avg_min, v_avg_max), sampled once per path
  double v_avg_max = 20.0;         // [m/s]
  double steer_req_max_deg = 30.0; // [deg] delta_req ~ U(-this, this) every step
  double accel_req_max = 2.0;      // [m/s^2] a_req ~ U(-this, this) above v_avg, U(0, this) below
  // [m/s^2] v_ref capped by sqrt(this / |curvature|) and made reachable with
  // vehicle.max_accel (track/speed_profile.h); 0: off (the paper's paths,
  // which ask for up to ~60 m/s^2 of lateral acceleration).
  double max_lateral_accel = 0.0;

  // Each field's range ("path.<key>").
  static const RangeTable<PathGenParams>& Ranges();
  // The rules between fields, their ranges aside: the spacing at most the
  // length and 1e6 waypoints, v_avg_min <= v_avg_max.
  std::string CheckRules() const;
  // "" if valid (the ranges, then the rules), else "path.<key> = <value>: <why>".
  std::string Validate() const;
};

struct Projection;

struct Path {
  std::vector<double> x, y, v_ref;  // waypoints
  std::vector<double> s;            // cumulative arc length at each waypoint, s[0] = 0
  // Set for a path resampled from a finer polyline (ArcLengthResampler, so
  // every generated path): waypoint k lies at arc length
  // min(k * resampled_spacing, resampled_length) of that polyline. Progress
  // is counted along it, which is known before the path's last waypoint is
  // (docs/environment.md, "Progress"). 0: not resampled, progress along s.
  double resampled_spacing = 0.0;  // [m]
  double resampled_length = 0.0;   // [m]

  std::size_t size() const { return x.size(); }
  std::size_t segments() const { return x.empty() ? 0 : x.size() - 1; }
  double length() const { return s.empty() ? 0.0 : s.back(); }

  // Recomputes s from x, y (and forgets resampled_*). Call after editing the waypoints.
  void ComputeArcLength();

  // Fraction of the path behind projection `p`, in [0, 1] (docs/environment.md).
  double Progress(const Projection& p) const;

  // Reference speed interpolated linearly at arc length `at` (clamped).
  double VRefAt(double at) const;
  // Position interpolated at arc length `at` (clamped to the path).
  void PointAt(double at, double* px, double* py) const;
  // Tangent heading of the segment containing arc length `at`.
  double HeadingAt(double at) const;
  // Index of the segment that contains arc length `at` (clamped).
  std::size_t SegmentAt(double at) const;

  // Time the reference takes to drive the path: the sum over segments, in
  // order, of SegmentTime (segment length over the mean of its two v_ref).
  double ReferenceTime() const;
  double SegmentTime(std::size_t i) const { return (s[i + 1] - s[i]) / (0.5 * (v_ref[i] + v_ref[i + 1])); }

  // Empty if usable, else what is wrong (fewer than 2 waypoints, non-finite
  // values, v_ref outside [kMinVRef, kMaxVRef], coordinates beyond
  // kMaxCoordinate, zero-length segments), naming the waypoint.
  std::string Validate() const;
};

// The test tracks are GeneratePath(kTestSeedBase + i, ...), i = 0, 1, ...;
// training draws its paths' seeds below it, so no test track is ever
// trained on (train/trainer.h), and validation's above (kValidationSeedBase).
constexpr std::uint64_t kTestSeedBase = 1'000'000'000'000ULL;

// Generates the path of `seed`: a pure function of (seed, params, vehicle).
Path GeneratePath(std::uint64_t seed, const PathGenParams& params, const VehicleParams& vehicle);

// Resamples a densely sampled polyline, as it grows, to waypoints every
// `spacing` metres of arc length (0, spacing, 2 spacing, ..., up to a total),
// interpolating position and v_ref linearly: Emit appends the waypoints the
// polyline's points so far determine, the same waypoints, bit for bit, as
// resampling the finished polyline.
class ArcLengthResampler {
 public:
  // Starts `out` (cleared, its buffers kept) for waypoints every `spacing`
  // metres up to `total` (at most the finished polyline's length).
  void Start(double spacing, double total, Path* out);
  // `dense`: the polyline's first points (all of them when `dense_complete`).
  void Emit(const Path& dense, bool dense_complete, Path* out);
  std::size_t final_size() const { return final_size_; }
  // Arc length of the dense polyline at waypoint k.
  double ArcAt(std::size_t k) const { return std::min(static_cast<double>(k) * spacing_, total_); }

 private:
  double spacing_ = 1.0, total_ = 0.0;
  std::size_t final_size_ = 0;
  std::size_t seg_ = 0;  // dense segment of the next waypoint
};

// GeneratePath into reused buffers, whole or a few waypoints at a time (for
// an environment that needs only the part of the path ahead of the car): the
// waypoints, in order, are exactly those of GeneratePath (which is built on
// this).
class PathGenerator {
 public:
  PathGenerator(const PathGenParams& params, const VehicleParams& vehicle);

  // The whole path of `seed` in *out, speed cap included.
  void Generate(std::uint64_t seed, Path* out);
  // Starts the path of `seed` in *out (cleared; its buffers are reused).
  void Start(std::uint64_t seed, Path* out);
  // Appends waypoints until *out has `size` of them or is complete. Without
  // the speed cap (params.max_lateral_accel > 0), whose backward pass needs
  // the whole path: Generate applies it.
  void ExtendTo(std::size_t size, Path* out);
  // Waypoints of the finished path.
  std::size_t final_size() const { return resampler_.final_size(); }
  bool complete(const Path& out) const { return out.size() == final_size(); }

 private:
  // Drives the generating trajectory until its arc length reaches `arc` or
  // the path's length.
  void DriveTo(double arc);

  PathGenParams params_;
  VehicleParams vehicle_;
  Rng rng_;
  double v_avg_ = 0.0;
  VehicleState state_;
  std::size_t steps_ = 0;
  Path dense_;  // the generating trajectory so far
  ArcLengthResampler resampler_;
};

// A user's path at the waypoint spacing the controllers are made for. The
// policies' observation reads the waypoints ahead by index (a fixed number
// of them), so a path at another spacing would be another input: a policy
// trained at 1 m sees a 5 m-spaced curve five times as sharp. A path whose
// segments (the last one aside) are all within 1 % of `spacing` is kept as
// it is; any other is resampled by arc length along its polyline, waypoints
// every `spacing` metres with x, y and v_ref interpolated linearly, plus its
// end point (unless that is within 1 % of a spacing of the last waypoint).
struct SpacedPath {
  Path path;
  bool resampled = false;
  double median_spacing = 0.0;  // [m] of the path as given
};
SpacedPath AtWaypointSpacing(const Path& given, double spacing);

// CSV with header `x,y,v_ref`. Errors name the file and line.
Path LoadPathCsv(const std::string& file);
std::string PathToCsv(const Path& path);
void SavePathCsv(const Path& path, const std::string& file);

// The projection of a point onto the path.
struct Projection {
  std::size_t segment = 0;  // segment index i (between waypoints i and i+1)
  double t = 0.0;           // position along the segment, in [0, 1]
  double s = 0.0;           // arc length of the projected point
  // Unsigned distance from the point to the polyline; past the end of the
  // last segment, the distance to that segment's line (the overshoot of the
  // step that reaches the end is along the path, not across it).
  double cte = 0.0;
  double v_ref = 0.0;       // v_ref interpolated at s
  bool at_end() const { return t >= 1.0 && last_segment; }
  bool last_segment = false;
};

// Projects points that move forward along a path. Each call searches forward
// from the previous projection over a window of arc length (at least three
// segments), so a step costs O(1) amortised and never scans the whole path;
// it also keeps the projection from jumping to a distant part of a path that
// comes back near itself.
class PathTracker {
 public:
  PathTracker() = default;
  explicit PathTracker(const Path* path) { Reset(path); }

  // Starts at the first waypoint.
  void Reset(const Path* path);
  // Projects (px, py), searching forward from the previous projection.
  const Projection& Update(double px, double py);
  // The search window of Update(px, py): segments from the previous
  // projection's (`first`) on, up to the first waypoint after first + 2
  // whose arc length exceeds `s_end`. Update reads no waypoint beyond that
  // one, which lets a path still being generated provide just enough.
  struct Window {
    std::size_t first = 0;
    double s_end = 0.0;
  };
  Window SearchWindow(double px, double py) const;
  // Update with the window SearchWindow(px, py) gave.
  const Projection& Update(double px, double py, const Window& w);
  const Projection& projection() const { return proj_; }

  // Projection of a point onto one segment (also used by the brute-force test).
  static Projection ProjectOnSegment(const Path& path, std::size_t i, double px, double py);

 private:
  const Path* path_ = nullptr;
  Projection proj_;
  double last_px_ = 0.0, last_py_ = 0.0;
};

}  // namespace pf
