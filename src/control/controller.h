// The one interface every driver implements: the learned DDPG policy and the
// classical controllers (pure pursuit, Stanley, MPC). The evaluation harness
// and the CLI only see this interface, so every controller is measured by the
// same code on the same tracks.
#pragma once

#include <memory>
#include <string>

#include "env/env.h"

namespace pf {

class Controller {
 public:
  virtual ~Controller() = default;

  // Short identifier, e.g. "pure_pursuit"; used in tables and file names.
  virtual std::string name() const = 0;

  // Called once after every env.Reset, before the first Act.
  virtual void Reset(const PathFollowEnv& env) = 0;

  // The normalised action [steer, accel] in [-1, 1]^2 for the env's current
  // state. A controller may read anything the env exposes (observation,
  // state, path, projection); the learned policy reads only the observation.
  virtual Action Act(const PathFollowEnv& env) = 0;
};

}  // namespace pf
