// Test-only paths shared by the controller and path-geometry tests.
#pragma once

#include <cmath>
#include <vector>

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

// Mean of v[from, to).
inline double Mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

}  // namespace testpaths
}  // namespace pf
