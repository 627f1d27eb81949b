#include "agent/train_params.h"

#include <cmath>
#include <cstdint>

#include "common/io.h"

namespace pf {

namespace {

// Integers as integers, doubles in their shortest exact form (1e-300, not 0.000000).
std::string Text(int v) { return std::to_string(v); }
std::string Text(double v) { return FormatExact(v); }

template <typename T>
std::string Range(const char* key, T v, T lo, T hi, const char* unit = "") {
  if (v >= lo && v <= hi) return {};
  return std::string(key) + " = " + Text(v) + ": must be in [" + Text(lo) + ", " + Text(hi) + "]" + unit;
}

}  // namespace

std::string TrainParams::Validate() const {
  const std::string checks[] = {
      seed < 1'000'000ULL ? std::string() : "train.seed = " + std::to_string(seed) + ": must be < 1000000",
      Range("train.epochs", epochs, 1, 1000),
      Range("train.episodes_per_epoch", episodes_per_epoch, 1, 1000000),
      Range("train.checkpoint_every", checkpoint_every, 0, 1000000),
      Range("train.initial_explore_episodes", initial_explore_episodes, 0, 100000000),
      Range("train.noise_sigma_scale", noise_sigma_scale, 0.0, 10.0),
      Range("train.noise_amp_scale", noise_amp_scale, 0.0, 10.0),
      Range("train.noise_omega_scale", noise_omega_scale, 0.0, 100.0),
      Range("train.noise_decay", noise_decay, 0.0, 1.0),
      Range("train.validate_every", validate_every, 0, 1000000),
      Range("train.validation_tracks", validation_tracks, 1, 10000),
      Range("ddpg.replay_capacity", replay_capacity, 1, 10000000),
      Range("ddpg.batch_size", batch_size, 1, 4096),
      Range("ddpg.learning_starts", learning_starts, 1, 100000000),
      Range("ddpg.update_every", update_every, 1, 1000),
      Range("ddpg.updates_per_step", updates_per_step, 0, 100),
      Range("ddpg.gamma", gamma, 0.0, 1.0),
      Range("ddpg.tau", tau, 0.0, 1.0),
      Range("ddpg.actor_lr", actor_lr, 0.0, 1.0),
      Range("ddpg.critic_lr", critic_lr, 0.0, 1.0),
      Range("ddpg.critic_weight_decay", critic_weight_decay, 0.0, 1.0),
      Range("ddpg.lr_decay", lr_decay, 0.0, 1.0),
      Range("ddpg.lr_decay_start_epoch", lr_decay_start_epoch, 0, 1000),
      Range("ddpg.hidden", hidden, 1, 4096),
      Range("ddpg.obs_scale_position", obs_scale_position, 1e-6, 1e3),
      Range("ddpg.obs_scale_speed", obs_scale_speed, 1e-6, 1e3),
      Range("ddpg.obs_scale_v", obs_scale_v, 1e-6, 1e3),
  };
  for (const std::string& c : checks)
    if (!c.empty()) return c;
  if (end_bootstrap != "next" && end_bootstrap != "last")
    return "ddpg.end_bootstrap = \"" + end_bootstrap + "\": must be \"next\" or \"last\"";
  if (select_policy != "best" && select_policy != "last")
    return "train.select_policy = \"" + select_policy + "\": must be \"best\" or \"last\"";
  if (select_metric != "reward" && select_metric != "table1")
    return "train.select_metric = \"" + select_metric + "\": must be \"reward\" or \"table1\"";
  if (select_policy == "best" && validate_every == 0)
    return "train.select_policy = \"best\" needs validations: train.validate_every must be > 0";
  if (learning_starts < batch_size)
    return "ddpg.learning_starts = " + std::to_string(learning_starts) + ": must be >= ddpg.batch_size";
  if (replay_capacity < batch_size)
    return "ddpg.replay_capacity = " + std::to_string(replay_capacity) + ": must be >= ddpg.batch_size";
  return {};
}

}  // namespace pf
