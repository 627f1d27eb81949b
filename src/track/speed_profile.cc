#include "track/speed_profile.h"

#include <algorithm>
#include <cmath>

#include "track/local_projection.h"

namespace pf {

namespace {

// The largest speed [m/s] at curvature kappa with lateral acceleration a_lat.
double CorneringSpeed(double a_lat, double kappa) {
  const double k = std::abs(kappa);
  return k > 0.0 ? std::sqrt(a_lat / k) : INFINITY;
}

void CapByCurvature(double max_lateral_accel, Path* path) {
  std::vector<double>& v = path->v_ref;
  for (std::size_t i = 0; i < path->size(); ++i) {
    const double cap = CorneringSpeed(max_lateral_accel, SpeedCapCurvature(*path, i));
    const double floor = std::min(kSpeedCapFloor, v[i]);
    v[i] = std::max(std::min(v[i], cap), floor);
  }
}

// v_to <= sqrt(v_from^2 + 2 a ds), written to leave v_to bit-identical when
// the bound does not bind.
void LimitBySpeedChange(double v_from, double a, double ds, double* v_to) {
  const double reachable = std::sqrt(v_from * v_from + 2.0 * a * ds);
  if (*v_to > reachable) *v_to = reachable;
}

void MakeReachable(double max_long_accel, Path* path) {
  std::vector<double>& v = path->v_ref;
  const std::vector<double>& s = path->s;
  for (std::size_t i = 0; i + 1 < v.size(); ++i)
    LimitBySpeedChange(v[i], max_long_accel, s[i + 1] - s[i], &v[i + 1]);
  for (std::size_t i = v.size() - 1; i > 0; --i)
    LimitBySpeedChange(v[i], max_long_accel, s[i] - s[i - 1], &v[i - 1]);
}

}  // namespace

double SpeedCapCurvature(const Path& path, std::size_t i) {
  return PathCurvature(path, path.s[i], kSpeedCapCurvatureHalfWindow);
}

void CapSpeedByLateralAccel(double max_lateral_accel, double max_long_accel, Path* path) {
  if (!(max_lateral_accel > 0.0) || path->size() < 2) return;
  CapByCurvature(max_lateral_accel, path);
  if (max_long_accel > 0.0) MakeReachable(max_long_accel, path);
}

}  // namespace pf
