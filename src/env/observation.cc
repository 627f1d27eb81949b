// The agent's observation as a function of a state and its projection
// (docs/environment.md). Its own file so that the policy runtime, which
// builds observations of predicted states, links it without the simulator.
#include <algorithm>
#include <cmath>

#include "env/env.h"

namespace pf {

void BuildObservation(const Path& path, const Projection& p, const VehicleState& est, Observation* out) {
  Observation& obs = *out;
  const std::size_t n = path.size();
  // First waypoint with arc length greater than s.
  std::size_t first = p.segment + 1;
  while (first < n && path.s[first] <= p.s) ++first;
  const double c = std::cos(est.theta), s = std::sin(est.theta);
  for (int k = 0; k < kLookaheadWaypoints; ++k) {
    const std::size_t i = std::min(first + static_cast<std::size_t>(k), n - 1);
    const double dx = path.x[i] - est.x, dy = path.y[i] - est.y;
    obs[2 * k] = c * dx + s * dy;       // forward
    obs[2 * k + 1] = -s * dx + c * dy;  // left
    obs[2 * kLookaheadWaypoints + k] = est.v - path.v_ref[i];
  }
  obs[3 * kLookaheadWaypoints] = est.v;
  obs[3 * kLookaheadWaypoints + 1] = est.delta;
}

}  // namespace pf
