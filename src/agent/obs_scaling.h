// The agent's fixed observation scaling: the environment returns SI units;
// the networks see each group multiplied by a constant so that its typical
// magnitude is about one. The constants are settings (learner.obs_scale_*),
// saved in every policy file, and applied identically in training and acting.
// The agent's input is the scaled 77 numbers followed by the action history
// (env.action_history pairs, already in [-1, 1], unscaled).
#pragma once

#include <array>
#include <string>

#include "control/observation.h"

namespace pf {

// Room for the largest agent input (a residual policy's has its base's
// action after the history, agent/residual.h).
constexpr int kMaxAgentObsSize = kObsSize + 2 * kMaxActionHistory + 2;
using AgentObservation = std::array<float, kMaxAgentObsSize>;

struct ObsScaling {
  float position = 0.1f;  // waypoint x', y' [m]
  float speed = 0.2f;     // v - v_ref_i [m/s]
  float v = 0.05f;        // v [m/s]
  float delta = 1.0f;     // delta [rad]; set to 1 / max_steer

  // Writes the scaled observation into out[kObsSize].
  void Apply(const Observation& obs, float* out) const {
    for (int i = ObsIndex::kPositionBegin; i < ObsIndex::kPositionEnd; ++i)
      out[i] = static_cast<float>(obs[i]) * position;
    for (int i = ObsIndex::kSpeedErrorBegin; i < ObsIndex::kSpeedErrorEnd; ++i)
      out[i] = static_cast<float>(obs[i]) * speed;
    out[ObsIndex::kSpeed] = static_cast<float>(obs[ObsIndex::kSpeed]) * v;
    out[ObsIndex::kSteer] = static_cast<float>(obs[ObsIndex::kSteer]) * delta;
  }
  // Writes the whole agent input: Apply, then `history_len` numbers of the
  // action history, into out[kObsSize + history_len].
  void Apply(const Observation& obs, const double* history, int history_len, float* out) const {
    Apply(obs, out);
    for (int i = 0; i < history_len; ++i) out[kObsSize + i] = static_cast<float>(history[i]);
  }
};

}  // namespace pf
