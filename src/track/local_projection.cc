#include "track/local_projection.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pf {

double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // in [-pi, pi]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

namespace {

// Projection onto segment i, its position only (segment, t, s, the
// projected point, the tangent and the signed lateral offset); t is clamped
// to [0, 1] except on the first segment (t may go below 0) and the last (t
// may exceed 1).
LocalProjection ProjectOnSegmentPosition(const Path& path, std::size_t i, double px, double py) {
  const double ax = path.x[i], ay = path.y[i];
  const double dx = path.x[i + 1] - ax, dy = path.y[i + 1] - ay;
  const double len = path.s[i + 1] - path.s[i];
  const double inv_len = 1.0 / len;
  LocalProjection p;
  p.segment = i;
  p.tx = dx * inv_len;
  p.ty = dy * inv_len;
  double t = ((px - ax) * dx + (py - ay) * dy) * inv_len * inv_len;
  const double t_lo = i == 0 ? -std::numeric_limits<double>::infinity() : 0.0;
  const double t_hi = i + 2 == path.size() ? std::numeric_limits<double>::infinity() : 1.0;
  t = std::clamp(t, t_lo, t_hi);
  p.t = t;
  p.s = path.s[i] + t * len;
  p.px = ax + t * dx;
  p.py = ay + t * dy;
  // Signed: cross(tangent, point - projection) > 0 when the point is left.
  const double ex = px - p.px, ey = py - p.py;
  const double cross = p.tx * ey - p.ty * ex;
  const double dist = std::hypot(ex, ey);
  p.lateral = cross >= 0.0 ? dist : -dist;
  return p;
}

// The rest of the projection on its segment: the heading (blended with the
// neighbour on the side of the segment the point is on), the curvature and
// the reference speed with its slope.
void CompleteProjection(const Path& path, LocalProjection* pp) {
  LocalProjection& p = *pp;
  const std::size_t i = p.segment;
  const double t = p.t;
  const double dx = path.x[i + 1] - path.x[i], dy = path.y[i + 1] - path.y[i];
  const double len = path.s[i + 1] - path.s[i];
  const double inv_len = 1.0 / len;
  p.heading = std::atan2(dy, dx);
  const bool before = t < 0.5;
  const std::size_t j = before ? i - 1 : i + 1;  // neighbour segment
  if ((before && i > 0) || (!before && i + 2 < path.size())) {
    const double hj = std::atan2(path.y[j + 1] - path.y[j], path.x[j + 1] - path.x[j]);
    const double mid_i = 0.5 * (path.s[i] + path.s[i + 1]);
    const double mid_j = 0.5 * (path.s[j] + path.s[j + 1]);
    const double kappa = WrapAngle(hj - p.heading) / (mid_j - mid_i);  // signed by direction
    p.curvature = kappa;
    p.heading_smooth = p.heading + kappa * (p.s - mid_i);
  } else {
    p.heading_smooth = p.heading;
  }
  const double tc = std::clamp(t, 0.0, 1.0);
  p.v_ref = path.v_ref[i] + tc * (path.v_ref[i + 1] - path.v_ref[i]);
  p.dvref_ds = (t > 0.0 && t < 1.0) ? (path.v_ref[i + 1] - path.v_ref[i]) * inv_len : 0.0;
}

}  // namespace

LocalProjection ProjectLocal(const Path& path, double px, double py, std::size_t first_segment,
                             double s_max) {
  const std::size_t nseg = path.segments();
  const std::size_t first = std::min(first_segment, nseg - 1);
  // The nearest segment by position; the heading and speed only for it.
  LocalProjection best = ProjectOnSegmentPosition(path, first, px, py);
  double best_d = std::abs(best.lateral);
  for (std::size_t i = first + 1; i < nseg; ++i) {
    if (i > first + 2 && path.s[i] > s_max) break;
    const LocalProjection c = ProjectOnSegmentPosition(path, i, px, py);
    const double d = std::abs(c.lateral);
    if (d < best_d) {
      best = c;
      best_d = d;
    }
  }
  CompleteProjection(path, &best);
  return best;
}

double PathCurvature(const Path& path, double at, double half_window) {
  // The polyline turns only at its vertices: the heading change between the
  // segments containing at -/+ half_window, over the arc length between the
  // middles of those two segments (exact for a regularly sampled circle).
  const std::size_t i = path.SegmentAt(at - half_window);
  const std::size_t j = path.SegmentAt(at + half_window);
  if (j <= i) return 0.0;
  const double mid_i = 0.5 * (path.s[i] + path.s[i + 1]);
  const double mid_j = 0.5 * (path.s[j] + path.s[j + 1]);
  const double hi = std::atan2(path.y[j + 1] - path.y[j], path.x[j + 1] - path.x[j]);
  const double lo = std::atan2(path.y[i + 1] - path.y[i], path.x[i + 1] - path.x[i]);
  return WrapAngle(hi - lo) / (mid_j - mid_i);
}

}  // namespace pf
