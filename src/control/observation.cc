// The agent's observation as a function of a state and its projection
// (docs/environment.md).
#include <algorithm>
#include <cmath>

#include "control/observation.h"

namespace pf {

std::size_t FirstWaypointAhead(const Path& path, const Projection& p) {
  std::size_t first = p.segment + 1;
  while (first < path.size() && path.s[first] <= p.s) ++first;
  return first;
}

void BuildObservation(const Path& path, const Projection& p, const VehicleState& est, Observation* out,
                      bool extend_past_end) {
  Observation& obs = *out;
  const std::size_t n = path.size();
  const std::size_t first = FirstWaypointAhead(path, p);
  const double c = std::cos(est.theta), s = std::sin(est.theta);
  // Beyond the last waypoint: either it again, or points along the last
  // segment's direction spaced like the path's waypoints (only worked out
  // when the look-ahead reaches past the end).
  const std::size_t last = n - 1;
  double step = 0.0, ux = 0.0, uy = 0.0;
  if (extend_past_end && first + kLookaheadWaypoints - 1 > last) {
    step = path.length() / static_cast<double>(last);
    const double seg_len = path.s[last] - path.s[last - 1];
    ux = (path.x[last] - path.x[last - 1]) / seg_len;
    uy = (path.y[last] - path.y[last - 1]) / seg_len;
  }
  for (int k = 0; k < kLookaheadWaypoints; ++k) {
    const std::size_t j = first + static_cast<std::size_t>(k);
    const std::size_t i = std::min(j, last);
    double px = path.x[i], py = path.y[i];
    if (extend_past_end && j > last) {
      const double beyond = static_cast<double>(j - last) * step;
      px += beyond * ux;
      py += beyond * uy;
    }
    const double dx = px - est.x, dy = py - est.y;
    obs[ObsIndex::Forward(k)] = c * dx + s * dy;
    obs[ObsIndex::Left(k)] = -s * dx + c * dy;
    obs[ObsIndex::SpeedError(k)] = est.v - path.v_ref[i];
  }
  obs[ObsIndex::kSpeed] = est.v;
  obs[ObsIndex::kSteer] = est.delta;
}

}  // namespace pf
