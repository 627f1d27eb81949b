// Many environments stepped together, for batch learners: the engine of the
// Python VectorEnv (docs/python.md). One call steps every environment and
// writes the results into caller-owned arrays (numpy buffers from Python), so
// nothing per environment happens outside C++.
//
// Episodes follow Gymnasium's default "next-step" autoreset: the step that
// ends an environment's episode reports terminated or truncated with the
// episode's last observation; the next Step ignores that environment's action
// and starts its next episode instead, reporting the first observation of the
// new episode with reward 0 and both flags false.
//
// Each environment draws the paths of its episodes from its own EpisodeSeeds
// stream, the same stream a single Python environment uses, so environment i
// of a vector reset with seed s drives exactly the episodes of a single
// environment reset with seed s + i.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/rng.h"
#include "env/env.h"
#include "track/path.h"

namespace pf {

// The generated paths one environment drives, episode after episode: a
// seeded stream of path seeds below `limit` (at most kTestSeedBase: training
// seeds), so a learner driving it never sees a test or validation track.
class EpisodeSeeds {
 public:
  explicit EpisodeSeeds(std::uint64_t seed = 0, std::uint64_t limit = kTestSeedBase) : rng_(seed), limit_(limit) {}
  void Seed(std::uint64_t seed) { rng_.Seed(seed); }
  std::uint64_t Next() { return rng_.Below(limit_); }

 private:
  Rng rng_;
  std::uint64_t limit_;
};

// Settings of a VectorEnv beyond its environments' config.
struct VectorEnvOptions {
  // 0: every episode drives a new generated path (any training seed),
  // generated as far as the episode needs it.
  // K > 0: episodes drive the paths of seeds 0 .. K-1 (drawn uniformly by
  // each environment's stream), each generated whole once and kept, so a
  // reset costs a copy instead of a generation (docs/python.md).
  std::uint64_t path_seeds = 0;  // in [0, 1000000]

  std::string Validate() const;
};

// Length of the observation an agent gets: the 77 numbers, then the action
// history (env.action_history pairs, newest first; docs/environment.md).
int AgentObservationSize(const PathFollowEnv& env);
// Writes that observation as float32 into dst[0 .. AgentObservationSize).
void WriteAgentObservation(const PathFollowEnv& env, float* dst);

// Caller-owned output arrays, each with num_envs rows (obs: num_envs x
// obs_size, row-major). `end_reason` holds EndReason values.
struct VectorEnvOutput {
  float* obs = nullptr;
  double* reward = nullptr;
  bool* terminated = nullptr;
  bool* truncated = nullptr;
  double* cte = nullptr;
  double* v_ref = nullptr;
  double* s = nullptr;
  double* progress = nullptr;
  std::int8_t* end_reason = nullptr;
  std::uint64_t* path_seed = nullptr;
};

class VectorEnv {
 public:
  // `make_env` builds each environment (e.g. MakeEnv of a config).
  VectorEnv(int num_envs, const std::function<PathFollowEnv()>& make_env,
            const VectorEnvOptions& options = VectorEnvOptions{});

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int obs_size() const { return obs_size_; }

  // Starts a new episode in every environment. With `seeds` (num_envs
  // values) environment i's stream is seeded with seeds[i] first; without,
  // the streams continue.
  void Reset(const std::uint64_t* seeds, const VectorEnvOutput& out);

  // Steps every environment with actions[2 i], actions[2 i + 1] (next-step
  // autoreset, see above). All actions that will be used are checked first:
  // on a NaN or infinite one nothing is stepped and pf::Error names it.
  void Step(const float* actions, const VectorEnvOutput& out);
  void Step(const double* actions, const VectorEnvOutput& out);

  PathFollowEnv& env(int i) { return envs_[static_cast<std::size_t>(i)]; }
  std::uint64_t path_seed(int i) const { return path_seeds_[static_cast<std::size_t>(i)]; }

 private:
  template <typename T>
  void StepImpl(const T* actions, const VectorEnvOutput& out);
  void StartEpisode(std::size_t i, const VectorEnvOutput& out);
  void WriteRow(std::size_t i, const VectorEnvOutput& out);

  VectorEnvOptions options_;
  std::vector<PathFollowEnv> envs_;
  std::vector<EpisodeSeeds> streams_;
  std::vector<Path> path_cache_;         // options_.path_seeds > 0: by seed, empty until first driven
  std::vector<std::uint64_t> path_seeds_;
  std::vector<char> autoreset_;  // episode ended in the last Step
  int obs_size_ = kObsSize;
  bool started_ = false;
};

}  // namespace pf
