// Path geometry shared by the model-based controllers (MPC and Stanley):
// a windowed, signed projection of any point onto the path (the env only
// projects the rear axle), the local curvature of the polyline, and angle
// wrapping.
//
// The projection searches a window of segments forward from a hint, like
// PathTracker, so it never scans the whole path and never jumps to a distant
// part of a path that comes back near itself. Beyond the ends of the path the
// first and last segments are extended as straight lines (t may leave
// [0, 1] there), so a prediction that runs past the end of the path is
// measured against the path's continuation instead of being pulled back
// towards the end point.
#pragma once

#include <cstddef>

#include "track/path.h"

namespace pf {

// Angle wrapped to (-pi, pi].
double WrapAngle(double a);

struct LocalProjection {
  std::size_t segment = 0;  // segment index i (between waypoints i and i+1)
  double t = 0.0;           // position along the segment; < 0 or > 1 only beyond the path's ends
  double s = 0.0;           // arc length of the projected point (may leave [0, length] beyond the ends)
  double lateral = 0.0;     // signed distance, > 0 when the point is left of the path [m]
  double heading = 0.0;     // heading of the segment [rad]
  // Heading interpolated linearly between the middles of neighbouring
  // segments (continuous along the path, unlike the polyline's own) [rad],
  // and the polyline's curvature there (heading change per metre) [1/m].
  double heading_smooth = 0.0;
  double curvature = 0.0;
  double tx = 1.0, ty = 0.0;    // unit tangent of the segment
  double px = 0.0, py = 0.0;    // the projected point
  double v_ref = 0.0;       // v_ref interpolated at s (held constant beyond the ends)
  double dvref_ds = 0.0;    // slope of v_ref along the segment [1/s] (0 beyond the ends)
};

// Projects (px, py) onto the segments first_segment, first_segment + 1, ...
// up to the first one that starts beyond arc length s_max (at least three
// segments are searched), returning the nearest.
LocalProjection ProjectLocal(const Path& path, double px, double py, std::size_t first_segment,
                             double s_max);

// Curvature [1/m] of the path at arc length `at`: the change of the tangent
// heading between the segments at at - half_window and at + half_window over
// the arc length between their middles
// (positive = turning left). Zero for paths shorter than the window.
double PathCurvature(const Path& path, double at, double half_window);

}  // namespace pf
