// What a controller is given and what it returns: the agent's observation
// (its layout named once, below), the normalised action, and ControlInput,
// everything a controller sees each step. Below the environment so that a
// controller, the shield and the policy runtime depend on this and not on
// the simulator (docs/architecture.md, docs/environment.md).
#pragma once

#include <array>
#include <cstddef>

#include "sim/actuators.h"
#include "sim/vehicle.h"
#include "track/path.h"

namespace pf {

constexpr int kLookaheadWaypoints = 25;
constexpr int kObsSize = 3 * kLookaheadWaypoints + 2;  // 77
constexpr int kActionSize = 2;

// At most this many past actions can be appended to the agent's observation.
constexpr int kMaxActionHistory = 10;

using Observation = std::array<double, kObsSize>;
using Action = Command;
// The last env.action_history actions given to Step (clipped), newest
// first, as [steer, accel] pairs; zeros before the first step.
using ActionHistory = std::array<double, 2 * kMaxActionHistory>;

// The observation's layout: for each of the kLookaheadWaypoints waypoints
// ahead, its position in the car's frame (forward, left) [m]; then each
// waypoint's speed error v - v_ref [m/s]; then the car's speed v [m/s] and
// steering angle delta [rad]. Every index into an Observation is written
// with these.
struct ObsIndex {
  static constexpr int kPositionBegin = 0;                             // forward/left pairs
  static constexpr int kPositionEnd = 2 * kLookaheadWaypoints;
  static constexpr int kSpeedErrorBegin = kPositionEnd;                // v - v_ref per waypoint
  static constexpr int kSpeedErrorEnd = kSpeedErrorBegin + kLookaheadWaypoints;
  static constexpr int kSpeed = kSpeedErrorEnd;                        // v
  static constexpr int kSteer = kSpeed + 1;                            // delta
  static constexpr int kSize = kSteer + 1;

  static constexpr int Forward(int waypoint) { return kPositionBegin + 2 * waypoint; }
  static constexpr int Left(int waypoint) { return kPositionBegin + 2 * waypoint + 1; }
  static constexpr int SpeedError(int waypoint) { return kSpeedErrorBegin + waypoint; }
};
static_assert(ObsIndex::kSize == kObsSize, "the layout covers the observation");

// What a controller is given each step: what a real controller has. The
// state is the sensors' estimate, the projection is that estimate's
// projection onto the path, the vehicle is the nominal model (never the
// simulated car's true parameters). docs/robustness.md.
struct ControlInput {
  const VehicleState& state;       // estimated state
  const Path& path;
  const Projection& projection;    // of the estimated rear axle
  const VehicleParams& vehicle;    // the nominal model
  double time;                     // [s] since the episode's start
  const Observation& observation;  // the 77 numbers, from the estimated state
};

// The 77-number observation (docs/environment.md) of a state `est` whose
// rear axle projects to `p` on `path`. The environment builds it from the
// estimated state; a controller that predicts ahead builds it from its
// prediction. `extend_past_end`: env.lookahead_past_end = "extend".
void BuildObservation(const Path& path, const Projection& p, const VehicleState& est, Observation* obs,
                      bool extend_past_end = false);
// The first waypoint with arc length greater than p.s: the observation's
// look-ahead is it and the kLookaheadWaypoints - 1 after it.
std::size_t FirstWaypointAhead(const Path& path, const Projection& p);

}  // namespace pf
