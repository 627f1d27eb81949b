#include "agent/learner_params.h"

#include "agent/learner.h"
#include "agent/range_check.h"
#include "common/error.h"

namespace pf {

std::string LearnerParams::Validate() const {
  const std::string checks[] = {
      CheckRange("ddpg.batch_size", batch_size, 1, 4096),
      CheckRange("ddpg.gamma", gamma, 0.0, 1.0),
      CheckRange("ddpg.tau", tau, 0.0, 1.0, /*open_low=*/true),
      CheckRange("ddpg.actor_lr", actor_lr, 0.0, 1.0, true),
      CheckRange("ddpg.critic_lr", critic_lr, 0.0, 1.0, true),
      CheckRange("ddpg.critic_weight_decay", critic_weight_decay, 0.0, 1.0),
      CheckRange("ddpg.hidden", hidden, 1, 4096),
      CheckRange("td3.policy_noise", td3.policy_noise, 0.0, 10.0),
      CheckRange("td3.noise_clip", td3.noise_clip, 0.0, 10.0),
      CheckRange("td3.policy_delay", td3.policy_delay, 1, 1000),
      CheckRange("sac.alpha_init", sac.alpha_init, 0.0, 100.0, true),
      CheckRange("sac.target_entropy", sac.target_entropy, -100.0, 100.0),
      CheckRange("sac.log_std_min", sac.log_std_min, -20.0, 5.0),
      CheckRange("sac.log_std_max", sac.log_std_max, -20.0, 5.0),
  };
  for (const std::string& c : checks)
    if (!c.empty()) return c;
  if (batch_norm && batch_size < 2)
    return "ddpg.batch_size = " + std::to_string(batch_size) + ": must be >= 2 with ddpg.batch_norm (batch statistics)";
  if (!(sac.log_std_min < sac.log_std_max)) return "sac.log_std_min must be < sac.log_std_max";
  if (!IsLearnerName(algorithm)) return "agent.algorithm = \"" + algorithm + "\": must be one of " + LearnerNames();
  return {};
}

const LearnerParams& CheckedForLearner(const LearnerParams& p, const NetworkShape& shape) {
  std::string err = p.Validate();
  if (err.empty()) err = shape.Validate();
  if (err.empty() && shape.batch_norm && p.batch_size < 2)
    err = "ddpg.batch_size must be >= 2 with BatchNorm (batch statistics)";
  if (!err.empty()) throw Error(err);
  return p;
}

NetworkShape NetworkShape::From(const LearnerParams& p, int obs_dim) {
  NetworkShape s;
  s.obs_dim = obs_dim;
  s.actor_hidden = s.actor_head_hidden = s.critic_hidden = p.hidden;
  s.batch_norm = p.batch_norm;
  return s;
}

std::string NetworkShape::Validate() const {
  for (auto [field, v] : {std::pair{"network.obs_dim", obs_dim},
                          {"network.actor_hidden", actor_hidden},
                          {"network.actor_head_hidden", actor_head_hidden},
                          {"network.critic_hidden", critic_hidden}})
    if (const std::string e = CheckRange(field, v, 1, 65536); !e.empty()) return e;
  return {};
}

nn::ActorSettings NetworkShape::actor_settings() const {
  nn::ActorSettings s;
  s.obs_dim = obs_dim;
  s.hidden = actor_hidden;
  s.head_hidden = actor_head_hidden;
  s.batch_norm = batch_norm;
  return s;
}

nn::CriticSettings NetworkShape::critic_settings() const {
  nn::CriticSettings s;
  s.obs_dim = obs_dim;
  s.action_dim = 2;
  s.hidden = critic_hidden;
  return s;
}

}  // namespace pf
