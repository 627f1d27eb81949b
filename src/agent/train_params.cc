#include "agent/train_params.h"

#include <cstdint>

#include "agent/range_check.h"

namespace pf {

std::string TrainParams::Validate() const {
  const std::string checks[] = {
      seed < 1'000'000ULL ? std::string() : "train.seed = " + std::to_string(seed) + ": must be < 1000000",
      CheckRange("train.epochs", epochs, 1, 1000),
      CheckRange("train.episodes_per_epoch", episodes_per_epoch, 1, 1000000),
      CheckRange("train.checkpoint_every", checkpoint_every, 0, 1000000),
      CheckRange("train.initial_explore_episodes", initial_explore_episodes, 0, 100000000),
      CheckRange("train.noise_sigma_scale", noise_sigma_scale, 0.0, 10.0),
      CheckRange("train.noise_amp_scale", noise_amp_scale, 0.0, 10.0),
      CheckRange("train.noise_omega_scale", noise_omega_scale, 0.0, 100.0),
      CheckRange("train.noise_decay", noise_decay, 0.0, 1.0),
      CheckRange("train.gaussian_sigma", gaussian_sigma, 0.0, 10.0),
      CheckRange("train.validate_every", validate_every, 0, 1000000),
      CheckRange("train.validation_tracks", validation_tracks, 1, 10000),
      learner.Validate(),
      CheckRange("ddpg.replay_capacity", replay_capacity, 1, 10000000),
      CheckRange("ddpg.learning_starts", learning_starts, 1, 100000000),
      CheckRange("ddpg.update_every", update_every, 1, 1000),
      CheckRange("ddpg.updates_per_step", updates_per_step, 0, 100),
      CheckRange("ddpg.lr_decay", lr_decay, 0.0, 1.0),
      CheckRange("ddpg.lr_decay_start_epoch", lr_decay_start_epoch, 0, 1000),
      CheckRange("ddpg.obs_scale_position", obs_scale_position, 1e-6, 1e3),
      CheckRange("ddpg.obs_scale_speed", obs_scale_speed, 1e-6, 1e3),
      CheckRange("ddpg.obs_scale_v", obs_scale_v, 1e-6, 1e3),
  };
  for (const std::string& c : checks)
    if (!c.empty()) return c;
  if (exploration != "sinusoidal" && exploration != "gaussian")
    return "train.exploration = \"" + exploration + "\": must be \"sinusoidal\" or \"gaussian\"";
  if (end_bootstrap != "next" && end_bootstrap != "last")
    return "ddpg.end_bootstrap = \"" + end_bootstrap + "\": must be \"next\" or \"last\"";
  if (select_policy != "best" && select_policy != "last")
    return "train.select_policy = \"" + select_policy + "\": must be \"best\" or \"last\"";
  if (select_metric != "reward" && select_metric != "table1")
    return "train.select_metric = \"" + select_metric + "\": must be \"reward\" or \"table1\"";
  if (select_policy == "best" && validate_every == 0)
    return "train.select_policy = \"best\" needs validations: train.validate_every must be > 0";
  if (learning_starts < learner.batch_size)
    return "ddpg.learning_starts = " + std::to_string(learning_starts) + ": must be >= ddpg.batch_size";
  if (replay_capacity < learner.batch_size)
    return "ddpg.replay_capacity = " + std::to_string(replay_capacity) + ": must be >= ddpg.batch_size";
  return {};
}

}  // namespace pf
