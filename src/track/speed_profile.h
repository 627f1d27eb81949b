// Friction-limited reference speed: caps a path's v_ref where the path curves
// too tightly for the available lateral acceleration, and makes the capped
// profile reachable with a bounded longitudinal acceleration.
#pragma once

#include <cstddef>

#include "track/path.h"

namespace pf {

// Half-width of the arc-length window the curvature is estimated over [m]:
// a waypoint's curvature is the heading change across +-this, so a single
// kink of a sampled polyline does not read as a near-zero radius.
constexpr double kSpeedCapCurvatureHalfWindow = 2.0;

// The lateral cap never takes v_ref below this [m/s] (or below the original
// value where that is lower), so a path never asks the car to stop.
constexpr double kSpeedCapFloor = 1.0;

// Curvature [1/m] of the path at waypoint i, the estimate the cap uses.
double SpeedCapCurvature(const Path& path, std::size_t i);

// Caps path.v_ref so that v^2 |kappa| <= max_lateral_accel [m/s^2] (kappa of
// SpeedCapCurvature, v_ref held at or above min(kSpeedCapFloor, original)),
// then makes the profile reachable with max_long_accel [m/s^2]: a forward
// pass v_{i+1}^2 <= v_i^2 + 2 a ds (acceleration) and a backward pass
// v_i^2 <= v_{i+1}^2 + 2 a ds (braking), ds the segment length. The passes
// only lower values, so both bounds hold at the end and v_ref never rises
// above the original; they never take a value below its neighbour's, so
// the floor still holds wherever 2 a ds >= kSpeedCapFloor^2.
// max_lateral_accel <= 0 leaves the path untouched; max_long_accel <= 0
// skips the reachability passes.
void CapSpeedByLateralAccel(double max_lateral_accel, double max_long_accel, Path* path);

}  // namespace pf
