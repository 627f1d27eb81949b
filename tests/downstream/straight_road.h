// The observation of a car on a straight road at its reference speed: the
// look-ahead waypoints 1, 2, ... m straight ahead, no speed error
// (docs/environment.md, "Observation").
#pragma once

#include "env/env.h"

inline pf::Observation StraightRoadObservation() {
  pf::Observation obs{};
  for (int k = 0; k < pf::kLookaheadWaypoints; ++k) {
    obs[2 * k] = 1.0 + k;  // forward [m]
    obs[2 * k + 1] = 0.0;  // left [m]
    obs[2 * pf::kLookaheadWaypoints + k] = 0.0;  // v - v_ref [m/s]
  }
  obs[3 * pf::kLookaheadWaypoints] = 5.0;  // v [m/s]
  obs[3 * pf::kLookaheadWaypoints + 1] = 0.0;  // steering angle [rad]
  return obs;
}
