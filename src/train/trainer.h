// A training run (docs/training.md; the algorithms: docs/algorithms.md), top to bottom:
//
//   for epoch in 0..epochs-1:                       learning rates x lr_decay per epoch
//                                                   after epoch lr_decay_start_epoch
//     for each of episodes_per_epoch episodes:
//       path   <- GeneratePath(TrainEpisodeSeed(seed, episode))
//       noise  <- new sinusoid parameters; amplitude m = noise_decay^episode
//       repeat until terminated or truncated:
//         a  <- uniform in [-1,1]^2            during the initial exploration phase
//               clip(mu(s) + m * noise(t))     afterwards
//         (a residual policy, agent.residual_base: s ends with the base's
//          action b, and the car gets clip(b + scale * a); agent/residual.h)
//         s', r, terminated, truncated <- env.step(a)
//         store (s, a, r, s', d = terminated)  never d = 1 for a truncation
//         after learning_starts transitions: updates_per_step learner updates
//       log a progress row; checkpoint every checkpoint_every episodes, and
//       after any episode that ends kCheckpointSeconds after the last checkpoint
//       every validate_every episodes after the uniform phase, and after the
//       last: drive the validation tracks without noise, keep the best weights
//   policy <- the best validated weights (select_policy = "best") or the last
//
// A run folder holds config.toml (resolved), progress.csv (a row per
// episode, appended as it ends), validation.csv (a row per validation,
// likewise), tensorboard/ (train.tensorboard: train/tensorboard.h), checkpoint.safetensors
// (everything needed to continue: networks, Adam moments, replay buffer,
// generator states, the best weights so far; train/checkpoint.h), and at the end
// policy.safetensors (the selected weights) beside policy_best.safetensors
// and policy_last.safetensors.
// All files are written atomically. Resuming from a checkpoint continues
// exactly as the uninterrupted run would have: the same seed gives
// bit-identical networks and progress numbers (except wall times).
// The checkpoint is checksummed and fully verified before a resume uses any
// of it; one process at a time writes a run folder (an flock on RUN/.lock);
// stale temporary files of interrupted writes are removed on start. See
// docs/reliability.md.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "config/config.h"
#include "train/train_observer.h"

namespace pf {

// Training never uses test seeds (>= kTestSeedBase): seed < 1e6 and
// episode < 1e6 keep this below 1e12.
std::uint64_t TrainEpisodeSeed(std::uint64_t run_seed, int episode);

// Validation tracks (train.validate_every) are kValidationSeedBase + i:
// above every training seed and above the test tracks 1e12 .. 1e12 + 9999.
constexpr std::uint64_t kValidationSeedBase = 2'000'000'000'000ULL;

// Wall-time checkpoints: besides every train.checkpoint_every episodes, a
// run checkpoints after the first episode that ends at least this many
// seconds after its last checkpoint (or its start), so a crash loses at most
// about a minute plus one episode. A constant, not a config setting.
constexpr double kCheckpointSeconds = 60.0;

// The checkpoint in a run folder (train/checkpoint.h), and what older
// pathfollow versions wrote instead (refused with a message saying so).
constexpr const char* kCheckpointFileName = "checkpoint.safetensors";
constexpr const char* kOldCheckpointFileName = "checkpoint.bin";

// Whether `run_dir` holds a checkpoint, of this or of an older pathfollow
// (resuming the latter is refused with a message saying so).
bool HoldsCheckpoint(const std::string& run_dir);

struct TrainSummary {
  int episodes_done = 0;   // in the whole run
  long total_steps = 0;
  bool finished = false;   // the whole schedule ran
  bool interrupted = false;
  double wall_seconds = 0; // of this process
  std::string policy_file; // when finished
  std::string selection;   // when finished: which weights policy_file holds
  int checkpoints_written = 0;  // by this process
};

struct TrainOptions {
  std::string run_dir;
  bool resume = false;           // continue from run_dir/checkpoint.safetensors
  bool progress_line = true;     // live line on stderr
  int stop_after_episodes = -1;  // stop (with a checkpoint) after this many episodes of this process; tests
  const std::atomic<bool>* interrupt = nullptr;  // set by a signal handler: checkpoint and stop
  double checkpoint_seconds = kCheckpointSeconds;  // < 0: no wall-time checkpoints; 0: after every episode (tests)
  // Called when the whole schedule has run, after the policy files are
  // written and before Train releases the run folder's lock: whatever it
  // writes into the run (the CLI's evaluation into RUN/eval) is written by
  // the lock's holder too. Not called for a run that stops early.
  std::function<void(const TrainSummary&)> on_finished;
  // Told of every episode's and validation's row (train/train_observer.h),
  // after progress.csv and the TensorBoard log (train.tensorboard); not
  // owned. One that returns false stops the run with a checkpoint.
  std::vector<TrainObserver*> observers;
};

// Runs (or resumes) a training run. Throws pf::Error on bad input.
TrainSummary Train(const Config& cfg, const TrainOptions& opts);

// The observation a transition's critic target bootstraps from
// (learner.end_bootstrap, train_params.h): next_obs, except on the step that
// completes the path with "last", where it is obs (the step's own start).
const float* BootstrapObservation(const std::string& end_bootstrap, EndReason reason, const float* obs,
                                  const float* next_obs);

// Reads the resolved config of an existing run (for --resume).
Config LoadRunConfig(const std::string& run_dir);

// Runs every check `train --resume RUN` makes on its checkpoint before
// it uses or writes anything (docs/reliability.md, "What a resume
// verifies"), against `cfg` (the run's config) and RUN/config.toml, and
// discards what it read. Writes nothing; throws pf::Error naming what is
// wrong. The checkpoint fuzz harness (tests/fuzz) drives resumes through it.
void VerifyCheckpoint(const Config& cfg, const std::string& run_dir);

}  // namespace pf
