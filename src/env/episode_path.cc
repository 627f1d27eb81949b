#include "env/episode_path.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"
#include "env/env.h"

namespace pf {

namespace {

// Waypoints generated at a time beyond what a reader asked for: fewer calls,
// and about one step of the generating trajectory each.
constexpr std::size_t kChunk = 4;

// Whether every generated path's time limit is certainly below
// kMaxEpisodeSteps, so that producing it on demand cannot defer Reset's error
// to a later step: a path's chords sum to at most its length, and its speed
// stays above v_avg_min - a dt (it falls only while above v_avg, by at most
// a dt a step, a = min(accel_req_max, max_accel)).
bool TimeLimitCertainlyBounded(const PathGenParams& gen, const VehicleParams& vehicle, double factor) {
  const double v_floor = gen.v_avg_min - std::min(gen.accel_req_max, vehicle.max_accel) * vehicle.dt;
  return v_floor > 0.0 && factor * 1.01 * gen.length / v_floor / vehicle.dt < 0.5 * kMaxEpisodeSteps;
}

}  // namespace

EpisodePath::EpisodePath(const PathGenParams& gen, const VehicleParams& vehicle, double time_limit_factor)
    : generator_(gen, vehicle),
      dt_(vehicle.dt),
      time_limit_factor_(time_limit_factor),
      on_demand_(gen.max_lateral_accel == 0.0 && TimeLimitCertainlyBounded(gen, vehicle, time_limit_factor)) {}

void EpisodePath::Generate(std::uint64_t seed) {
  reference_time_ = 0.0;
  timed_segments_ = 0;
  if (on_demand_) {
    generator_.Start(seed, &path_);
    generating_ = true;
    Extend(kChunk);
    return;
  }
  generator_.Generate(seed, &path_);
  Finish();
}

void EpisodePath::Assign(const Path& path) {
  path_ = path;
  reference_time_ = 0.0;
  timed_segments_ = 0;
  Finish();
}

const Path& EpisodePath::Complete() {
  if (generating_) Extend(generator_.final_size());
  return path_;
}

void EpisodePath::Extend(std::size_t size) {
  generator_.ExtendTo(std::max(size, path_.size() + kChunk), &path_);
  if (generator_.complete(path_))
    Finish();
  else
    AccumulateReferenceTime();
}

void EpisodePath::Finish() {
  generating_ = false;
  AccumulateReferenceTime();
  const double limit = TimeLimitOf(reference_time_);
  if (!(limit <= kMaxEpisodeSteps))
    throw Error("path: driving it at v_ref takes " + std::to_string(reference_time_) +
                " s, more than the episode limit of " + std::to_string(kMaxEpisodeSteps) + " steps allows");
  time_limit_ = static_cast<int>(limit);
}

void EpisodePath::AccumulateReferenceTime() {
  for (; timed_segments_ + 1 < path_.size(); ++timed_segments_) reference_time_ += path_.SegmentTime(timed_segments_);
}

double EpisodePath::TimeLimitOf(double reference_time) const {
  return std::ceil(time_limit_factor_ * reference_time / dt_);
}

void EpisodePath::Provide(std::size_t size) {
  if (generating_ && path_.size() < size) Extend(size);
}

void EpisodePath::ProvideSearchWindow(const PathTracker::Window& w) {
  // Update stops at a waypoint beyond first + 2 past s_end; one more waypoint
  // keeps every segment it projects on off the partial path's last one.
  while (generating_ && !(path_.size() >= w.first + 5 && path_.s[path_.size() - 2] > w.s_end))
    Extend(path_.size() + kChunk);
}

void EpisodePath::ProvideLookahead(const Projection& p) {
  // FirstWaypointAhead on the partial path is the finished path's unless it
  // ran off the partial end; either way the look-ahead needs this many.
  std::size_t needed;
  while (generating_ && (needed = FirstWaypointAhead(path_, p) + kLookaheadWaypoints) > path_.size())
    Extend(needed);
}

bool EpisodePath::TimeLimitReached(int steps) {
  // The reference time of the segments so far is a lower bound of the whole
  // path's (a sum of positive terms never falls as terms are added, in
  // floating point too), and so is its time limit.
  while (generating_) {
    if (static_cast<double>(steps) < TimeLimitOf(reference_time_)) return false;
    Extend(path_.size() + kChunk);
  }
  return steps >= time_limit_;
}

}  // namespace pf
