// The one interface every driver implements: the learned policies and the
// classical controllers (pure pursuit, Stanley, MPC). The evaluation harness
// and the CLI only see this interface, so every controller is measured by the
// same code on the same tracks.
//
// A controller is a function of what a real controller has (ControlInput in
// control/observation.h): the estimated state, the path, its own nominal vehicle model,
// the time and the observation built from the estimate — never the
// simulator's true state or true parameters.
#pragma once

#include <memory>
#include <string>

#include "control/supervision.h"
#include "control/observation.h"

namespace pf {

class Controller {
 public:
  virtual ~Controller() = default;

  // Short identifier, e.g. "pure_pursuit"; used in tables and file names.
  virtual std::string name() const = 0;

  // Called once after every env.Reset, before the first Act.
  virtual void Reset(const ControlInput& input) = 0;

  // The normalised action [steer, accel] in [-1, 1]^2.
  virtual Action Act(const ControlInput& input) = 0;

  // The command actually sent after the last Act, when something between
  // this controller and the car changed it (a residual policy's correction,
  // agent/residual.h): a controller that remembers the commands it sent
  // (dead-time compensation, tracked actuator states) remembers this one
  // instead. A controller that remembers nothing ignores it.
  virtual void Sent(const Action& /*sent*/) {}

  // The observation the last Act acted on, for a controller that acts on
  // one it builds itself (a policy with delay compensation or the extended
  // look-ahead); nullptr: it used the input's (or none).
  virtual const Observation* acted_on_observation() const { return nullptr; }

  // A supervising wrapper (control/shield.h) says who acted in the last Act
  // and why; a controller that drives alone returns nullptr.
  virtual const Supervision* supervision() const { return nullptr; }
  // The names of a supervisor's primary and fallback drivers (empty otherwise).
  virtual std::string primary_name() const { return {}; }
  virtual std::string fallback_name() const { return {}; }
};

}  // namespace pf
