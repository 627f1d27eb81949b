// Test-only paths and drivers shared by the controller tests (stanley_test,
// pure_pursuit_test, mpc_test, mpc_path_test).
#pragma once

#include <cmath>
#include <vector>

#include "control/controller.h"
#include "env/env.h"
#include "track/path.h"

namespace pf {
namespace testpaths {

// Straight along +x, waypoints every `spacing` metres.
inline Path Straight(double length, double v_ref, double spacing = 1.0) {
  Path p;
  const int n = static_cast<int>(std::floor(length / spacing)) + 1;
  for (int i = 0; i < n; ++i) {
    p.x.push_back(i * spacing);
    p.y.push_back(0.0);
    p.v_ref.push_back(v_ref);
  }
  p.ComputeArcLength();
  return p;
}

// A circle of signed curvature kappa (> 0 turns left) starting at the origin
// heading along +x, sampled every `spacing` metres of arc.
inline Path Circle(double kappa, double length, double v_ref, double spacing = 1.0) {
  Path p;
  const double r = 1.0 / kappa;
  const int n = static_cast<int>(std::floor(length / spacing)) + 1;
  for (int i = 0; i < n; ++i) {
    const double phi = i * spacing * kappa;
    p.x.push_back(r * std::sin(phi));
    p.y.push_back(r * (1.0 - std::cos(phi)));
    p.v_ref.push_back(v_ref);
  }
  p.ComputeArcLength();
  return p;
}

// Straight along +x to x = 20, then a lane change of `offset` metres (> 0
// to the left) over 2 m, then straight on.
inline Path StepAside(double offset, double v_ref) {
  Path p;
  for (int i = 0; i <= 20; ++i) {
    p.x.push_back(i);
    p.y.push_back(0.0);
  }
  for (int i = 22; i <= 120; ++i) {
    p.x.push_back(i);
    p.y.push_back(offset);
  }
  p.v_ref.assign(p.x.size(), v_ref);
  p.ComputeArcLength();
  return p;
}

// Straight along +x for `straight` metres, then an arc of curvature kappa
// (> 0 turns left) of `arc` metres, sampled every metre.
inline Path StraightThenArc(double straight, double kappa, double arc, double v_ref) {
  Path p;
  for (int i = 0; i <= static_cast<int>(straight); ++i) {
    p.x.push_back(i);
    p.y.push_back(0.0);
  }
  const double r = 1.0 / kappa;
  for (int i = 1; i <= static_cast<int>(arc); ++i) {
    const double phi = i * kappa;
    p.x.push_back(straight + r * std::sin(phi));
    p.y.push_back(r * (1.0 - std::cos(phi)));
  }
  p.v_ref.assign(p.x.size(), v_ref);
  p.ComputeArcLength();
  return p;
}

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

// Mean of v[from, to).
inline double Mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

}  // namespace testpaths
}  // namespace pf
