// The path of one episode (docs/environment.md, "Paths"): a user's path, or
// a generated one that is produced as the car needs it, so that an episode
// ending after 20 m does not pay for generating 400 m. Everything the
// environment computes from the path (projections, observations, progress,
// the time limit) is bit for bit what the finished path gives: each reader
// first asks for the waypoints it is about to read, and the generator's
// waypoints do not depend on how far it has gone.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sim/vehicle.h"
#include "track/path.h"

namespace pf {

// An episode may last at most this many steps: far beyond any path the
// generator or a user file gives at a sensible speed, and small enough that
// the per-step logs stay in memory (docs/reliability.md).
constexpr double kMaxEpisodeSteps = 10'000'000.0;

class EpisodePath {
 public:
  // `time_limit_factor`: env.time_limit_factor (the limit is
  // ceil(factor * ReferenceTime / dt) steps).
  EpisodePath(const PathGenParams& gen, const VehicleParams& vehicle, double time_limit_factor);

  // Starts the path of `seed`. Throws pf::Error if driving it at v_ref takes
  // more than kMaxEpisodeSteps.
  void Generate(std::uint64_t seed);
  // Takes a (validated) path. Throws as Generate does.
  void Assign(const Path& path);

  // The waypoints so far: all of them once the path is complete.
  const Path& partial() const { return path_; }
  bool generating() const { return generating_; }
  // The whole path.
  const Path& Complete();

  // Provides waypoints [0, size) (all of them if there are fewer).
  void Provide(std::size_t size);
  // Provides what a tracker's Update reads in window `w`.
  void ProvideSearchWindow(const PathTracker::Window& w);
  // Provides what BuildObservation reads at projection p.
  void ProvideLookahead(const Projection& p);

  // Whether an episode `steps` steps long has reached the time limit.
  bool TimeLimitReached(int steps);
  int time_limit_steps() {
    Complete();
    return time_limit_;
  }

 private:
  void Extend(std::size_t size);
  // The path is complete: its reference time and time limit.
  void Finish();
  void AccumulateReferenceTime();
  double TimeLimitOf(double reference_time) const;

  PathGenerator generator_;
  double dt_;
  double time_limit_factor_;
  bool on_demand_;  // generated paths are produced as needed
  Path path_;
  bool generating_ = false;
  double reference_time_ = 0.0;  // of the segments timed so far, summed in order
  std::size_t timed_segments_ = 0;
  int time_limit_ = 0;
};

}  // namespace pf
