// Training the actuator estimator of the adaptive MPC (agent/adaptive_mpc.h,
// docs/robustness.md "A learned actuator estimator"), supervised, in
// simulation where the true car is known:
//
//   for round in 1..rounds:
//     for each of `episodes` training episodes (seeds TrainEpisodeSeed(seed, i)):
//       world <- train.randomize drawn for the episode (the true car)
//       drive it with the MPC told the nominal ([policy]) in round 1, told the
//         current estimator's estimate in later rounds (DAgger: the windows
//         the estimator will see when it drives), the commands sent with
//         N(0, noise^2) added
//       keep every step's window with the world's (dead time, steering lag)
//     fit the network to all windows kept so far: mean squared error of the
//       normalised targets, Adam, minibatches, `epochs` passes; 10 % of the
//       episodes held out to report the error in seconds
//   write DIR/policy.safetensors (agent/adaptive_mpc.h's file) and
//   DIR/estimator.csv (round, epoch, train loss, held-out mean |error| of
//   the dead time and of the steering lag in s)
#pragma once

#include <cstdint>
#include <string>

#include "agent/adaptive_mpc.h"
#include "config/config.h"

namespace pf {

struct EstimatorTrainOptions {
  std::string out_dir;
  std::uint64_t seed = 1;   // episodes, network initialisation, minibatches
  int episodes = 300;       // per round
  int rounds = 2;
  int epochs = 30;          // passes over the windows per round
  int batch_size = 256;
  double lr = 1e-3;
  int hidden = 64;          // width of the network's trunk (heads: half)
  double noise = 0.05;      // sigma of the noise on the commands sent (normalised)
  EstimatorSettings estimator;
};

struct EstimatorTrainSummary {
  std::string file;
  long windows = 0;
  double delay_error = 0.0;      // [s] held-out mean |error| after the last round
  double steer_lag_error = 0.0;  // [s]
};

// Needs train.randomize (the worlds to learn from). Throws pf::Error on bad
// settings.
EstimatorTrainSummary TrainEstimator(const Config& cfg, const EstimatorTrainOptions& o);

}  // namespace pf
