#include "env/vector_env.h"

#include <cmath>
#include <string>

#include "common/error.h"

namespace pf {

int AgentObservationSize(const PathFollowEnv& env) { return kObsSize + env.action_history_size(); }

void WriteAgentObservation(const PathFollowEnv& env, float* dst) {
  const Observation& o = env.observation();
  for (int k = 0; k < kObsSize; ++k) dst[k] = static_cast<float>(o[static_cast<std::size_t>(k)]);
  const ActionHistory& h = env.action_history();
  for (int k = 0; k < env.action_history_size(); ++k)
    dst[kObsSize + k] = static_cast<float>(h[static_cast<std::size_t>(k)]);
}

std::string VectorEnvOptions::Validate() const {
  if (path_seeds > 1'000'000) return "VectorEnv: path_seeds = " + std::to_string(path_seeds) + ": must be in [0, 1000000]";
  return {};
}

VectorEnv::VectorEnv(int num_envs, const std::function<PathFollowEnv()>& make_env, const VectorEnvOptions& options)
    : options_(options) {
  if (num_envs < 1 || num_envs > 1'000'000)
    throw Error("VectorEnv: num_envs = " + std::to_string(num_envs) + ": must be in [1, 1000000]");
  if (const std::string err = options.Validate(); !err.empty()) throw Error(err);
  // Reserved first: the environments must not move once they hold a path
  // (their path trackers point into it).
  envs_.reserve(static_cast<std::size_t>(num_envs));
  for (int i = 0; i < num_envs; ++i) envs_.push_back(make_env());
  streams_.assign(envs_.size(), EpisodeSeeds(0, options.path_seeds > 0 ? options.path_seeds : kTestSeedBase));
  path_cache_.resize(options.path_seeds);
  path_seeds_.assign(envs_.size(), 0);
  autoreset_.assign(envs_.size(), 0);
  obs_size_ = AgentObservationSize(envs_[0]);
}

void VectorEnv::WriteRow(std::size_t i, const VectorEnvOutput& out) {
  const PathFollowEnv& e = envs_[i];
  WriteAgentObservation(e, out.obs + i * static_cast<std::size_t>(obs_size_));
  const StepInfo& info = e.info();
  out.cte[i] = info.cte;
  out.v_ref[i] = info.v_ref;
  out.s[i] = info.s;
  out.progress[i] = info.progress;
  out.end_reason[i] = static_cast<std::int8_t>(info.end_reason);
  out.path_seed[i] = path_seeds_[i];
}

void VectorEnv::StartEpisode(std::size_t i, const VectorEnvOutput& out) {
  const std::uint64_t seed = streams_[i].Next();
  path_seeds_[i] = seed;
  if (options_.path_seeds == 0) {
    envs_[i].Reset(seed);
  } else {
    // The same episode as Reset(seed), with the path generated only once.
    Path& cached = path_cache_[seed];
    if (cached.size() == 0) cached = GeneratePath(seed, envs_[i].path_params(), envs_[i].vehicle_params());
    envs_[i].Reset(cached, seed);
  }
  autoreset_[i] = 0;
  out.reward[i] = 0.0;
  out.terminated[i] = false;
  out.truncated[i] = false;
  WriteRow(i, out);
}

void VectorEnv::Reset(const std::uint64_t* seeds, const VectorEnvOutput& out) {
  for (std::size_t i = 0; i < envs_.size(); ++i) {
    if (seeds) streams_[i].Seed(seeds[i]);
    StartEpisode(i, out);
  }
  started_ = true;
}

template <typename T>
void VectorEnv::StepImpl(const T* actions, const VectorEnvOutput& out) {
  if (!started_) throw Error("VectorEnv.step: call reset first");
  for (std::size_t i = 0; i < envs_.size(); ++i) {
    if (autoreset_[i]) continue;  // its action is ignored
    for (std::size_t j = 0; j < 2; ++j) {
      const double a = static_cast<double>(actions[2 * i + j]);
      if (!std::isfinite(a))
        throw Error("VectorEnv.step: actions[" + std::to_string(i) + ", " + std::to_string(j) + "] is " +
                    std::to_string(a) + "; actions must be finite numbers in [-1, 1]");
    }
  }
  for (std::size_t i = 0; i < envs_.size(); ++i) {
    if (autoreset_[i]) {
      StartEpisode(i, out);
      continue;
    }
    const Action a{static_cast<double>(actions[2 * i]), static_cast<double>(actions[2 * i + 1])};
    const StepResult r = envs_[i].Step(a);
    out.reward[i] = r.reward;
    out.terminated[i] = r.terminated;
    out.truncated[i] = r.truncated;
    autoreset_[i] = r.done();
    WriteRow(i, out);
  }
}

void VectorEnv::Step(const float* actions, const VectorEnvOutput& out) { StepImpl(actions, out); }
void VectorEnv::Step(const double* actions, const VectorEnvOutput& out) { StepImpl(actions, out); }

}  // namespace pf
