#include "train/policy_settings.h"

namespace pf {

ObsScaling ObsScalingOf(const Config& cfg) {
  ObsScaling s;
  s.position = static_cast<float>(cfg.train.obs_scale_position);
  s.speed = static_cast<float>(cfg.train.obs_scale_speed);
  s.v = static_cast<float>(cfg.train.obs_scale_v);
  s.delta = static_cast<float>(1.0 / cfg.vehicle.max_steer());
  return s;
}

PolicySettings PolicySettingsOf(const Config& cfg, const nn::ActorSettings& actor) {
  PolicySettings s;
  s.actor = actor;
  s.action_history = cfg.env.action_history;
  s.extend_lookahead = cfg.env.extend_lookahead();
  s.scaling = ObsScalingOf(cfg);
  s.vehicle = cfg.vehicle;
  s.algorithm = cfg.train.learner.algorithm;
  if (cfg.train.residual.active())
    s.residual = TellActuator(ResidualSettings{cfg.train.residual, cfg.stanley, cfg.pure_pursuit, cfg.mpc}, cfg.policy);
  return s;
}

}  // namespace pf
