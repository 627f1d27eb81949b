// The run the checkpoint harness resumes: small networks, a small replay
// buffer and short paths, so a checkpoint is a few tens of kilobytes and a
// resume check takes well under a millisecond. The seed generator
// (fuzz_seeds.cc) trains this run to write the seed checkpoints, and the
// harness verifies its inputs against the same config and config.toml.
#pragma once

#include "config/config.h"

namespace pf::fuzz {

inline Config CheckpointRunConfig() {
  Config c;
  c.path.length = 40.0;
  c.train.seed = 7;
  c.train.epochs = 2;
  c.train.episodes_per_epoch = 2;
  c.train.initial_explore_episodes = 1;
  c.train.validate_every = 1;
  c.train.validation_tracks = 1;
  c.train.checkpoint_every = 1;
  c.train.learner.hidden = 8;
  c.train.learner.batch_size = 8;
  c.train.learning_starts = 16;
  c.train.replay_capacity = 48;
  return c;
}

}  // namespace pf::fuzz
