#include "agent/replay_obs_stats.h"

#include <string>

namespace pf {

ObsStats ObsStatsFromReplayBuffer(const ReplayBuffer& buffer, const ObsScaling& scaling) {
  if (buffer.size() == 0 || buffer.obs_dim() < kObsSize) return ObsStats{};
  const ReplayBuffer::FieldView obs = buffer.obs();
  // The agent's input is the raw observation times its group's scaling
  // (agent/obs_scaling.h); dividing undoes it up to float rounding.
  auto get = [&](std::size_t n, Observation* x) {
    const auto row = static_cast<Eigen::Index>(n);
    for (int i = ObsIndex::kPositionBegin; i < ObsIndex::kPositionEnd; ++i)
      (*x)[i] = obs(row, i) / static_cast<double>(scaling.position);
    for (int i = ObsIndex::kSpeedErrorBegin; i < ObsIndex::kSpeedErrorEnd; ++i)
      (*x)[i] = obs(row, i) / static_cast<double>(scaling.speed);
    (*x)[ObsIndex::kSpeed] = obs(row, ObsIndex::kSpeed) / static_cast<double>(scaling.v);
    (*x)[ObsIndex::kSteer] = obs(row, ObsIndex::kSteer) / static_cast<double>(scaling.delta);
  };
  return ComputeObsStats(buffer.size(), get,
                         "replay buffer at the end of training: " + std::to_string(buffer.size()) + " transitions");
}

}  // namespace pf
