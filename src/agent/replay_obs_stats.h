// The observation statistics (control/obs_stats.h) of what a learner's
// replay buffer holds at the end of training: the policy file's "obs_stats".
#pragma once

#include "agent/obs_scaling.h"
#include "agent/replay_buffer.h"
#include "control/obs_stats.h"

namespace pf {

// The same over a replay buffer's stored observations: the first 77 numbers
// of each row, divided by the agent's scaling back to raw units. Empty
// (count 0) if the buffer holds nothing.
ObsStats ObsStatsFromReplayBuffer(const ReplayBuffer& buffer, const ObsScaling& scaling);

}  // namespace pf
