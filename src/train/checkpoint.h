// The training checkpoint, RUN/checkpoint.safetensors (kCheckpointFileName,
// train/trainer.h; docs/reliability.md):
// one safetensors file holding everything a run needs to continue exactly,
//
//   run/...       the trainer's state: episode and step counters, wall time,
//                 both generator states, the CSV rows so far, the best
//                 validation and its weights (a policy file), the CRC-32 of
//                 the run's config.toml
//   learner/...   the learner's named state tensors and optimisers
//                 (agent/learner_state.h)
//   replay/...    the replay buffer (agent/replay_buffer.h)
//
// and in its metadata "format" = "pathfollow-checkpoint", "version" = "4",
// "algorithm" and "checksum": the CRC-32 (8 lower-case hex digits) of the
// whole file with those 8 digits replaced by "00000000". Loading verifies
// the checksum, then every tensor and value, before anything is used.
#pragma once

#include <cstdint>
#include <string>

#include "agent/learner.h"
#include "agent/replay_buffer.h"
#include "agent/train_params.h"
#include "common/rng.h"

namespace pf {

// A validation's score: more tracks completed wins, then the higher value
// (train.select_metric: the reward per step, or minus the table1 score).
struct ValidationScore {
  int completed = -1;
  double value = 0.0;
  bool BetterThan(const ValidationScore& o) const {
    return completed != o.completed ? completed > o.completed : value > o.value;
  }
};

// Everything that changes during a run, beside the learner and the buffer.
struct TrainingState {
  int next_episode = 0;
  long total_steps = 0;
  double wall_before = 0.0;  // wall seconds of earlier processes
  Rng rng_explore, rng_replay;
  std::string progress_rows;    // CSV rows without the header
  std::string validation_rows;  // CSV rows without the header
  int best_episode = -1;        // episodes done when the best weights were validated; -1: none yet
  ValidationScore best;
  std::string best_policy;       // those weights as a policy file (safetensors bytes)
  std::uint32_t config_crc = 0;  // CRC-32 of the run's config.toml
};

// The checkpoint's bytes; `wall_total` is the wall seconds of the whole run
// so far (earlier processes + this one).
std::string EncodeCheckpoint(const TrainingState& st, double wall_total, const std::string& algorithm, Learner& learner,
                             const ReplayBuffer& buffer);

// Verifies `bytes` (the checksum first, then every tensor and value against
// the run's schedule and algorithm in `tp`) and loads them into `st`,
// `learner` and `buffer`, which have the run's sizes. Throws pf::Error
// "<where>: ..." on the first problem. (Whether st->config_crc matches the
// run's config.toml is the caller's check.)
void DecodeCheckpoint(const std::string& bytes, const std::string& where, const TrainParams& tp, TrainingState* st,
                      Learner* learner, ReplayBuffer* buffer);

// Writes the checksum into a checkpoint's bytes (after an edit; the fuzz
// harness and the tests use it to reach the checks behind the checksum).
// Throws pf::Error if the header holds no "checksum" entry to fill.
void SealCheckpoint(std::string* bytes);

}  // namespace pf
