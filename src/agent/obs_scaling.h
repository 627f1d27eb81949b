// The agent's fixed observation scaling: the environment returns SI units;
// the networks see each group multiplied by a constant so that its typical
// magnitude is about one. The constants are settings (ddpg.obs_scale_*),
// saved in every policy file, and applied identically in training and acting.
#pragma once

#include <string>

#include "env/env.h"

namespace pf {

struct ObsScaling {
  float position = 0.1f;  // waypoint x', y' [m]
  float speed = 0.2f;     // v - v_ref_i [m/s]
  float v = 0.05f;        // v [m/s]
  float delta = 1.0f;     // delta [rad]; set to 1 / max_steer

  // Writes the scaled observation into out[kObsSize].
  void Apply(const Observation& obs, float* out) const {
    for (int i = 0; i < 2 * kLookaheadWaypoints; ++i) out[i] = static_cast<float>(obs[i]) * position;
    for (int i = 2 * kLookaheadWaypoints; i < 3 * kLookaheadWaypoints; ++i)
      out[i] = static_cast<float>(obs[i]) * speed;
    out[3 * kLookaheadWaypoints] = static_cast<float>(obs[3 * kLookaheadWaypoints]) * v;
    out[3 * kLookaheadWaypoints + 1] = static_cast<float>(obs[3 * kLookaheadWaypoints + 1]) * delta;
  }
};

}  // namespace pf
