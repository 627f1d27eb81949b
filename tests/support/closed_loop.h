// Test-only closed loop: a controller driving the environment on one path,
// with what each step did (the controllers' closed-loop tests).
#pragma once

#include <vector>

#include "control/controller.h"
#include "env/env.h"
#include "support/test_paths.h"

namespace pf {
namespace testpaths {

struct Drive {
  std::vector<Action> actions;
  std::vector<VehicleState> states;  // after each step
  std::vector<double> cte;
  EndReason end = EndReason::kNone;
  double progress = 0.0;
};

// Runs one episode on the env's current path (Reset must have been called),
// at most max_steps steps.
inline Drive Run(PathFollowEnv& env, Controller& c, int max_steps = 1 << 30) {
  Drive d;
  c.Reset(env.control_input());
  for (int k = 0; k < max_steps && !env.done(); ++k) {
    const Action a = c.Act(env.control_input());
    d.actions.push_back(a);
    const StepResult r = env.Step(a);
    d.states.push_back(env.state());
    d.cte.push_back(r.info.cte);
    d.end = r.info.end_reason;
    d.progress = r.info.progress;
  }
  return d;
}

}  // namespace testpaths
}  // namespace pf
