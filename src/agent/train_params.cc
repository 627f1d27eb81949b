#include "agent/train_params.h"

#include <cstdint>


namespace pf {

const RangeTable<TrainParams>& TrainParams::Ranges() {
  using P = TrainParams;
  static const RangeTable<P> table = {
      {"train.seed", &P::seed, Range::Below(1e6)},
      {"train.epochs", &P::epochs, Range::Closed(1, 1000)},
      {"train.episodes_per_epoch", &P::episodes_per_epoch, Range::Closed(1, 1000000)},
      {"train.checkpoint_every", &P::checkpoint_every, Range::Closed(0, 1000000)},
      {"train.initial_explore_episodes", &P::initial_explore_episodes, Range::Closed(0, 100000000)},
      {"train.noise_sigma_scale", &P::noise_sigma_scale, Range::Closed(0.0, 10.0)},
      {"train.noise_amp_scale", &P::noise_amp_scale, Range::Closed(0.0, 10.0)},
      {"train.noise_omega_scale", &P::noise_omega_scale, Range::Closed(0.0, 100.0)},
      {"train.noise_decay", &P::noise_decay, Range::Closed(0.0, 1.0)},
      {"train.exploration", &P::exploration, Range::OneOf({"sinusoidal", "gaussian"})},
      {"train.gaussian_sigma", &P::gaussian_sigma, Range::Closed(0.0, 10.0)},
      {"train.validate_every", &P::validate_every, Range::Closed(0, 1000000)},
      {"train.validation_tracks", &P::validation_tracks, Range::Closed(1, 10000)},
      {"train.select_metric", &P::select_metric, Range::OneOf({"reward", "table1"})},
      {"train.keep_validated_policies", &P::keep_validated_policies, Range::Any()},
      {"train.tensorboard", &P::tensorboard, Range::Any()},
      {"train.select_policy", &P::select_policy, Range::OneOf({"best", "last"})},
      {"learner.replay_capacity", &P::replay_capacity, Range::Closed(1, 10000000)},
      {"learner.learning_starts", &P::learning_starts, Range::Closed(1, 100000000)},
      {"learner.update_every", &P::update_every, Range::Closed(1, 1000)},
      {"learner.updates_per_step", &P::updates_per_step, Range::Closed(0, 100)},
      {"learner.lr_decay", &P::lr_decay, Range::Closed(0.0, 1.0)},
      {"learner.lr_decay_start_epoch", &P::lr_decay_start_epoch, Range::Closed(0, 1000)},
      {"learner.end_bootstrap", &P::end_bootstrap, Range::OneOf({"next", "last"})},
      {"learner.obs_scale_position", &P::obs_scale_position, Range::Closed(1e-6, 1e3)},
      {"learner.obs_scale_speed", &P::obs_scale_speed, Range::Closed(1e-6, 1e3)},
      {"learner.obs_scale_v", &P::obs_scale_v, Range::Closed(1e-6, 1e3)},
  };
  return table;
}

std::string TrainParams::CheckRules() const {
  if (select_policy == "best" && validate_every == 0)
    return "train.select_policy = \"best\" needs validations: train.validate_every must be > 0";
  if (learning_starts < learner.batch_size)
    return ValueError("learner.learning_starts", learning_starts, "must be >= learner.batch_size");
  if (replay_capacity < learner.batch_size)
    return ValueError("learner.replay_capacity", replay_capacity, "must be >= learner.batch_size");
  return {};
}

std::string TrainParams::Validate() const {
  for (const std::string& err : {CheckRanges(*this, Ranges()), learner.Validate(), residual.Validate(), CheckRules()})
    if (!err.empty()) return err;
  return {};
}

}  // namespace pf
