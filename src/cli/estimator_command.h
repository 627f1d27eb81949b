// `pathfollow train-estimator`: trains the adaptive MPC's actuator
// estimator (train/estimator_training.h, docs/robustness.md).
#pragma once

#include "cli/commands.h"

namespace pf::cli {

Command AddTrainEstimatorCommand(CLI::App& root);

}  // namespace pf::cli
