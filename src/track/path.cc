#include "track/path.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "common/error.h"
#include "common/io.h"
#include "common/rng.h"
#include "track/speed_profile.h"

namespace pf {

const RangeTable<PathGenParams>& PathGenParams::Ranges() {
  using P = PathGenParams;
  static const RangeTable<P> table = {
      {"path.length", &P::length, Range::OpenLow(0.0, 1e6).Unit("m")},
      {"path.waypoint_spacing", &P::waypoint_spacing, Range::AtLeast(0.01).Unit("m")},  // and <= path.length
      {"path.v_avg_min", &P::v_avg_min, Range::OpenLow(0.0, kMaxVRef).Unit("m/s")},
      {"path.v_avg_max", &P::v_avg_max, Range::OpenLow(0.0, kMaxVRef).Unit("m/s")},  // and >= path.v_avg_min
      {"path.steer_req_max_deg", &P::steer_req_max_deg, Range::OpenHigh(0.0, 90.0).Unit("deg")},
      {"path.accel_req_max", &P::accel_req_max, Range::Closed(0.0, 100.0).Unit("m/s^2")},
      {"path.max_lateral_accel", &P::max_lateral_accel, Range::Closed(0.5, 30.0).OrOff(0.0).Unit("m/s^2")},
  };
  return table;
}

std::string PathGenParams::CheckRules() const {
  if (!(waypoint_spacing <= length))
    return ValueError("path.waypoint_spacing", waypoint_spacing, "must be <= path.length");
  // A million waypoints (32 MB) at most.
  if (!(length / waypoint_spacing <= 1e6))
    return ValueError("path.waypoint_spacing", waypoint_spacing, "gives more than 1e6 waypoints over path.length");
  if (!(v_avg_max >= v_avg_min)) return ValueError("path.v_avg_max", v_avg_max, "must be >= path.v_avg_min");
  return {};
}

std::string PathGenParams::Validate() const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  return CheckRules();
}

void Path::ComputeArcLength() {
  s.assign(x.size(), 0.0);
  for (std::size_t i = 1; i < x.size(); ++i) s[i] = s[i - 1] + std::hypot(x[i] - x[i - 1], y[i] - y[i - 1]);
  resampled_spacing = resampled_length = 0.0;
}

double Path::Progress(const Projection& p) const {
  if (resampled_spacing > 0.0) {
    auto arc = [&](std::size_t k) { return std::min(static_cast<double>(k) * resampled_spacing, resampled_length); };
    const double lo = arc(p.segment), hi = arc(p.segment + 1);
    return (lo + p.t * (hi - lo)) / resampled_length;
  }
  return p.s / length();
}

std::size_t Path::SegmentAt(double at) const {
  if (segments() == 0) return 0;
  // upper_bound gives the first waypoint beyond `at`; its segment starts one before.
  auto it = std::upper_bound(s.begin(), s.end(), at);
  std::size_t i = it == s.begin() ? 0 : static_cast<std::size_t>(it - s.begin()) - 1;
  return std::min(i, segments() - 1);
}

double Path::VRefAt(double at) const {
  if (size() == 1) return v_ref[0];
  const std::size_t i = SegmentAt(at);
  const double len = s[i + 1] - s[i];
  const double t = std::clamp((at - s[i]) / len, 0.0, 1.0);
  return v_ref[i] + t * (v_ref[i + 1] - v_ref[i]);
}

void Path::PointAt(double at, double* px, double* py) const {
  const std::size_t i = SegmentAt(at);
  const double len = s[i + 1] - s[i];
  const double t = std::clamp((at - s[i]) / len, 0.0, 1.0);
  *px = x[i] + t * (x[i + 1] - x[i]);
  *py = y[i] + t * (y[i + 1] - y[i]);
}

double Path::HeadingAt(double at) const {
  const std::size_t i = SegmentAt(at);
  return std::atan2(y[i + 1] - y[i], x[i + 1] - x[i]);
}

double Path::ReferenceTime() const {
  double t = 0.0;
  for (std::size_t i = 0; i + 1 < size(); ++i) t += SegmentTime(i);
  return t;
}

std::string Path::Validate() const {
  if (x.size() != y.size() || x.size() != v_ref.size() || s.size() != x.size())
    return "inconsistent waypoint arrays";
  if (size() < 2) return "a path needs at least 2 waypoints, got " + std::to_string(size());
  for (std::size_t i = 0; i < size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || !std::isfinite(v_ref[i]))
      return "waypoint " + std::to_string(i) + " has a non-finite value";
    if (!(v_ref[i] >= kMinVRef && v_ref[i] <= kMaxVRef))
      return "waypoint " + std::to_string(i) + ": v_ref = " + std::to_string(v_ref[i]) + " must be in [" +
             std::to_string(kMinVRef) + ", " + std::to_string(kMaxVRef) + "] m/s";
    if (!(std::abs(x[i]) <= kMaxCoordinate && std::abs(y[i]) <= kMaxCoordinate))
      return "waypoint " + std::to_string(i) + ": |x| and |y| must be at most " + std::to_string(kMaxCoordinate) +
             " m";
    if (i > 0 && !(s[i] - s[i - 1] > 1e-9))
      return "waypoint " + std::to_string(i) + " repeats the previous one (zero-length segment)";
  }
  return {};
}

Path GeneratePath(std::uint64_t seed, const PathGenParams& params, const VehicleParams& vehicle) {
  Path path;
  PathGenerator(params, vehicle).Generate(seed, &path);
  return path;
}

PathGenerator::PathGenerator(const PathGenParams& params, const VehicleParams& vehicle)
    : params_(params), vehicle_(vehicle) {}

void PathGenerator::Generate(std::uint64_t seed, Path* out) {
  Start(seed, out);
  ExtendTo(final_size(), out);
  CapSpeedByLateralAccel(params_.max_lateral_accel, vehicle_.max_accel, out);
}

void PathGenerator::Start(std::uint64_t seed, Path* out) {
  rng_.Seed(seed);
  v_avg_ = rng_.Uniform(params_.v_avg_min, params_.v_avg_max);
  state_ = VehicleState{};
  state_.v = v_avg_;
  steps_ = 0;
  dense_.x.assign(1, state_.x);
  dense_.y.assign(1, state_.y);
  dense_.v_ref.assign(1, state_.v);
  dense_.s.assign(1, 0.0);
  // Waypoints sit at arc lengths 0, spacing, ..., length of the driven
  // (dense) trajectory, which ends at or just beyond `length`; the last
  // step's overshoot is dropped.
  resampler_.Start(params_.waypoint_spacing, params_.length, out);
}

void PathGenerator::DriveTo(double arc) {
  const double steer_max = params_.steer_req_max_deg * kDegToRad;
  // A bound that no valid parameters reach: the speed never falls below
  // v_avg - accel_req_max * dt, so the length grows every step.
  const std::size_t max_steps = 100'000'000;
  while (dense_.s.back() < params_.length && dense_.s.back() < arc) {
    if (steps_++ >= max_steps) throw Error("path generation did not reach path.length");
    const double delta_req = rng_.Uniform(-steer_max, steer_max);
    const double a_req = state_.v > v_avg_ ? rng_.Uniform(-params_.accel_req_max, params_.accel_req_max)
                                           : rng_.Uniform(0.0, params_.accel_req_max);
    state_ = StepVehicle(vehicle_, state_, delta_req, a_req);
    const double ds = std::hypot(state_.x - dense_.x.back(), state_.y - dense_.y.back());
    dense_.x.push_back(state_.x);
    dense_.y.push_back(state_.y);
    dense_.v_ref.push_back(state_.v);
    dense_.s.push_back(dense_.s.back() + ds);
  }
}

void PathGenerator::ExtendTo(std::size_t size, Path* out) {
  size = std::min(size, final_size());
  if (out->size() >= size) return;
  DriveTo(resampler_.ArcAt(size - 1));
  resampler_.Emit(dense_, dense_.s.back() >= params_.length, out);
}

void ArcLengthResampler::Start(double spacing, double total, Path* out) {
  spacing_ = spacing;
  total_ = total;
  final_size_ = static_cast<std::size_t>(std::floor(total / spacing + 1e-9)) + 1;
  seg_ = 0;
  for (std::vector<double>* v : {&out->x, &out->y, &out->v_ref, &out->s}) {
    v->clear();
    v->reserve(final_size_);
  }
  out->resampled_spacing = spacing;
  out->resampled_length = total;
}

void ArcLengthResampler::Emit(const Path& dense, bool dense_complete, Path* out) {
  if (dense.size() < 2) return;
  while (out->size() < final_size_) {
    const double at = ArcAt(out->size());
    // Waypoint `at` is settled once the polyline reaches it: the segment
    // search below then stops where it would in the finished polyline.
    if (!dense_complete && dense.s.back() < at) return;
    while (seg_ + 2 < dense.size() && dense.s[seg_ + 1] < at) ++seg_;
    const double len = dense.s[seg_ + 1] - dense.s[seg_];
    const double t = len > 0.0 ? std::clamp((at - dense.s[seg_]) / len, 0.0, 1.0) : 0.0;
    const double px = dense.x[seg_] + t * (dense.x[seg_ + 1] - dense.x[seg_]);
    const double py = dense.y[seg_] + t * (dense.y[seg_ + 1] - dense.y[seg_]);
    out->s.push_back(out->x.empty() ? 0.0 : out->s.back() + std::hypot(px - out->x.back(), py - out->y.back()));
    out->x.push_back(px);
    out->y.push_back(py);
    out->v_ref.push_back(dense.v_ref[seg_] + t * (dense.v_ref[seg_ + 1] - dense.v_ref[seg_]));
  }
}

SpacedPath AtWaypointSpacing(const Path& given, double spacing) {
  SpacedPath out;
  std::vector<double> seg;
  for (std::size_t i = 0; i + 1 < given.size(); ++i) seg.push_back(given.s[i + 1] - given.s[i]);
  if (seg.empty() || !(spacing > 0.0)) {
    out.path = given;
    return out;
  }
  std::vector<double> sorted = seg;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  out.median_spacing = sorted[sorted.size() / 2];
  bool fits = true;
  for (std::size_t i = 0; i + 1 < seg.size(); ++i)  // the last segment may be shorter
    if (std::fabs(seg[i] - spacing) > 0.01 * spacing) fits = false;
  if (seg.back() > 1.01 * spacing) fits = false;
  if (fits) {
    out.path = given;
    return out;
  }
  out.resampled = true;
  Path& p = out.path;
  const double total = given.length();
  ArcLengthResampler resampler;
  resampler.Start(spacing, total, &p);
  resampler.Emit(given, true, &p);
  if (total - static_cast<double>(p.size() - 1) * spacing > 0.01 * spacing) {  // the end point
    p.x.push_back(given.x.back());
    p.y.push_back(given.y.back());
    p.v_ref.push_back(given.v_ref.back());
  }
  p.ComputeArcLength();  // the arc along the waypoints driven, not the given polyline's
  return out;
}

namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace

namespace {

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(Trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) return fields;
    start = comma + 1;
  }
}

// Lines ending in \n, \r\n or \r (Excel and old Mac files), without a
// UTF-8 byte-order mark (Excel's "CSV UTF-8" writes one).
std::vector<std::string> SplitLines(std::string text) {
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);
  std::vector<std::string> lines;
  std::string cur;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\r' || text[i] == '\n') {
      lines.push_back(cur);
      cur.clear();
      if (text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
    } else {
      cur += text[i];
    }
  }
  if (!cur.empty()) lines.push_back(cur);
  return lines;
}

}  // namespace

Path LoadPathCsv(const std::string& file) {
  const std::vector<std::string> lines = SplitLines(ReadFile(file, kPathFileLimit));
  Path p;
  int lineno = 0;
  bool header_seen = false;
  std::size_t columns = 0;
  std::size_t col_x = 0, col_y = 0, col_v = 0;
  auto fail = [&](const std::string& why) {
    throw Error(file + ":" + std::to_string(lineno) + ": " + why);
  };
  for (const std::string& line : lines) {
    ++lineno;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> fields = SplitCsvLine(t);
    if (!header_seen) {
      // Named columns in any order; others (e.g. the index pandas writes) are ignored.
      const char* names[3] = {"x", "y", "v_ref"};
      std::size_t* cols[3] = {&col_x, &col_y, &col_v};
      for (int k = 0; k < 3; ++k) {
        const auto n = std::count(fields.begin(), fields.end(), names[k]);
        if (n == 0) fail("the header '" + t + "' has no column '" + names[k] + "' (it needs x, y and v_ref)");
        if (n > 1) fail("the header '" + t + "' names column '" + names[k] + "' twice");
        *cols[k] = static_cast<std::size_t>(std::find(fields.begin(), fields.end(), names[k]) - fields.begin());
      }
      columns = fields.size();
      header_seen = true;
      continue;
    }
    if (fields.size() != columns)
      fail("expected " + std::to_string(columns) + " comma-separated values as in the header, got " +
           std::to_string(fields.size()));
    double vals[3];
    const std::size_t cols[3] = {col_x, col_y, col_v};
    for (int k = 0; k < 3; ++k) {
      const std::string& field = fields[cols[k]];
      const std::string column = "column " + std::to_string(cols[k] + 1);
      if (field.empty()) fail(column + " is empty");
      char* end = nullptr;
      errno = 0;
      vals[k] = std::strtod(field.c_str(), &end);
      if (end != field.c_str() + field.size()) fail(column + " '" + field + "' is not a number");
      if (errno == ERANGE || !std::isfinite(vals[k]))
        fail(column + " '" + field + "' is not a finite number that a double holds");
    }
    // The limits of Path::Validate, here with the file and line.
    if (!(vals[2] >= kMinVRef && vals[2] <= kMaxVRef))
      fail("v_ref " + fields[col_v] + " is not in [" + FormatExact(kMinVRef) + ", " + FormatExact(kMaxVRef) + "] m/s");
    if (!(std::abs(vals[0]) <= kMaxCoordinate && std::abs(vals[1]) <= kMaxCoordinate))
      fail("x " + fields[col_x] + ", y " + fields[col_y] + ": coordinates must be within " +
           FormatExact(kMaxCoordinate) + " m of the origin");
    if (!p.x.empty() && std::hypot(vals[0] - p.x.back(), vals[1] - p.y.back()) <= 1e-9)
      fail("waypoint repeats the previous one (zero-length segment)");
    p.x.push_back(vals[0]);
    p.y.push_back(vals[1]);
    p.v_ref.push_back(vals[2]);
  }
  if (!header_seen) throw Error(file + ": empty file, expected the header 'x,y,v_ref'");
  if (p.size() < 2) throw Error(file + ": a path needs at least 2 waypoints, got " + std::to_string(p.size()));
  p.ComputeArcLength();
  if (const std::string err = p.Validate(); !err.empty()) throw Error(file + ": " + err);
  return p;
}

std::string PathToCsv(const Path& path) {
  std::string out = "x,y,v_ref\n";
  for (std::size_t i = 0; i < path.size(); ++i)
    out += FormatExact(path.x[i]) + "," + FormatExact(path.y[i]) + "," + FormatExact(path.v_ref[i]) + "\n";
  return out;
}

void SavePathCsv(const Path& path, const std::string& file) { WriteFileAtomic(file, PathToCsv(path)); }

Projection PathTracker::ProjectOnSegment(const Path& path, std::size_t i, double px, double py) {
  const double ax = path.x[i], ay = path.y[i];
  const double dx = path.x[i + 1] - ax, dy = path.y[i + 1] - ay;
  const double len2 = dx * dx + dy * dy;
  const double t_line = ((px - ax) * dx + (py - ay) * dy) / len2;
  const double t = std::clamp(t_line, 0.0, 1.0);
  Projection p;
  p.segment = i;
  p.t = t;
  p.s = path.s[i] + t * (path.s[i + 1] - path.s[i]);
  p.last_segment = i + 2 == path.size();
  if (p.last_segment && t_line > 1.0) {
    // Past the path's end (the step that reaches it overshoots by up to
    // v * dt): the error is measured across the last segment's direction,
    // so the overshoot along the path is not counted as cross-track error.
    p.cte = std::abs((px - ax) * dy - (py - ay) * dx) / std::sqrt(len2);
  } else {
    p.cte = std::hypot(px - (ax + t * dx), py - (ay + t * dy));
  }
  p.v_ref = path.v_ref[i] + t * (path.v_ref[i + 1] - path.v_ref[i]);
  return p;
}

void PathTracker::Reset(const Path* path) {
  path_ = path;
  proj_ = ProjectOnSegment(*path, 0, path->x[0], path->y[0]);
  last_px_ = path->x[0];
  last_py_ = path->y[0];
}

PathTracker::Window PathTracker::SearchWindow(double px, double py) const {
  // How far the point moved, plus the previous error (the nearest point can
  // run ahead of the car by about that much in a curve), plus slack.
  const double moved = std::hypot(px - last_px_, py - last_py_);
  return {proj_.segment, proj_.s + 2.0 * moved + proj_.cte + 2.0};
}

const Projection& PathTracker::Update(double px, double py) { return Update(px, py, SearchWindow(px, py)); }

const Projection& PathTracker::Update(double px, double py, const Window& w) {
  const Path& p = *path_;
  const std::size_t nseg = p.segments();
  Projection best = ProjectOnSegment(p, w.first, px, py);
  for (std::size_t i = w.first + 1; i < nseg; ++i) {
    if (i > w.first + 2 && p.s[i] > w.s_end) break;
    // Segment i lies within half its length of its midpoint (at most half
    // |dx| + |dy|), so a point farther from the midpoint than best.cte +
    // that + a margin is farther from the segment than from the best one:
    // its cte cannot be the smaller one, and skipping it chooses what
    // projecting it would (ProjectOnSegment's arithmetic is left as it is,
    // to the last bit). The margin covers the rounding of these few
    // operations on coordinates up to kMaxCoordinate, and the cte's own
    // error. The last segment, where cte is measured otherwise past the
    // end, is always projected.
    const double dx = p.x[i + 1] - p.x[i], dy = p.y[i + 1] - p.y[i];
    const double mx = p.x[i] + 0.5 * dx - px, my = p.y[i] + 0.5 * dy - py;
    const double clear = best.cte + 0.5 * (std::abs(dx) + std::abs(dy)) + 1e-9 * (1.0 + std::abs(px) + std::abs(py));
    if (i + 2 < p.size() && mx * mx + my * my > clear * clear) continue;
    const Projection cand = ProjectOnSegment(p, i, px, py);
    if (cand.cte < best.cte) best = cand;
  }
  proj_ = best;
  last_px_ = px;
  last_py_ = py;
  return proj_;
}

}  // namespace pf
