#include "agent/learner_params.h"

#include "agent/learner.h"
#include "common/error.h"

namespace pf {

const RangeTable<Td3Params>& Td3Params::Ranges() {
  static const RangeTable<Td3Params> table = {
      {"td3.policy_noise", &Td3Params::policy_noise, Range::Closed(0.0, 10.0)},
      {"td3.noise_clip", &Td3Params::noise_clip, Range::Closed(0.0, 10.0)},
      {"td3.policy_delay", &Td3Params::policy_delay, Range::Closed(1, 1000)},
  };
  return table;
}

const RangeTable<SacParams>& SacParams::Ranges() {
  static const RangeTable<SacParams> table = {
      {"sac.alpha_init", &SacParams::alpha_init, Range::OpenLow(0.0, 100.0)},
      {"sac.autotune", &SacParams::autotune, Range::Any()},
      {"sac.target_entropy", &SacParams::target_entropy, Range::Closed(-100.0, 100.0)},
      {"sac.log_std_min", &SacParams::log_std_min, Range::Closed(-20.0, 5.0)},  // and < log_std_max
      {"sac.log_std_max", &SacParams::log_std_max, Range::Closed(-20.0, 5.0)},
  };
  return table;
}

const RangeTable<LearnerParams>& LearnerParams::Ranges() {
  using P = LearnerParams;
  static const RangeTable<P> table = {
      {"agent.algorithm", &P::algorithm, Range::Registered(IsLearnerName, LearnerNames)},
      {"learner.batch_size", &P::batch_size, Range::Closed(1, 4096)},
      {"learner.gamma", &P::gamma, Range::Closed(0.0, 1.0)},
      {"learner.tau", &P::tau, Range::OpenLow(0.0, 1.0)},
      {"learner.actor_lr", &P::actor_lr, Range::OpenLow(0.0, 1.0)},
      {"learner.critic_lr", &P::critic_lr, Range::OpenLow(0.0, 1.0)},
      {"learner.critic_weight_decay", &P::critic_weight_decay, Range::Closed(0.0, 1.0)},
      {"learner.hidden", &P::hidden, Range::Closed(1, 4096)},
      {"learner.batch_norm", &P::batch_norm, Range::Any()},
  };
  return table;
}

std::string LearnerParams::CheckRules() const {
  if (batch_norm && batch_size < 2)
    return ValueError("learner.batch_size", batch_size, "must be >= 2 with learner.batch_norm (batch statistics)");
  if (!(sac.log_std_min < sac.log_std_max))
    return ValueError("sac.log_std_min", sac.log_std_min, "must be < sac.log_std_max");
  return {};
}

std::string LearnerParams::Validate() const {
  for (const std::string& err : {CheckRanges(*this, Ranges()), CheckRanges(td3, Td3Params::Ranges()),
                                 CheckRanges(sac, SacParams::Ranges()), CheckRules()})
    if (!err.empty()) return err;
  return {};
}

const LearnerParams& CheckedForLearner(const LearnerParams& p, const NetworkShape& shape) {
  std::string err = p.Validate();
  if (err.empty()) err = shape.Validate();
  if (err.empty() && shape.batch_norm && p.batch_size < 2)
    err = "learner.batch_size must be >= 2 with BatchNorm (batch statistics)";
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
    if (const std::string e = Range::Closed(1, 65536).Check(field, v); !e.empty()) return e;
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
