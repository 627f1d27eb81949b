#include "track/speed_profile.h"

#include <cmath>

#include <gtest/gtest.h>

namespace pf {
namespace {

Path StraightLine(double v_ref) {
  Path p;
  for (int i = 0; i <= 100; ++i) {
    p.x.push_back(i * 1.0);
    p.y.push_back(0.5 * i);  // not axis-aligned
    p.v_ref.push_back(v_ref);
  }
  p.ComputeArcLength();
  return p;
}

// Three quarters of a circle with waypoints about 1 m apart.
Path Circle(double radius, double v_ref) {
  Path p;
  const int n = static_cast<int>(std::round(1.5 * M_PI * radius));
  for (int i = 0; i <= n; ++i) {
    const double a = i * 1.5 * M_PI / n;
    p.x.push_back(radius * std::sin(a));
    p.y.push_back(radius * (1.0 - std::cos(a)));
    p.v_ref.push_back(v_ref);
  }
  p.ComputeArcLength();
  return p;
}

Path Generated(std::uint64_t seed) { return GeneratePath(seed, PathGenParams{}, VehicleParams{}); }

TEST(SpeedProfile, GeneratedPathsRespectLateralAndLongitudinalBounds) {
  const double a_lat = 3.0, a_long = 2.0;
  for (std::uint64_t seed : {1u, 2u, 3u, 11u, 42u}) {
    const Path orig = Generated(seed);
    Path p = orig;
    CapSpeedByLateralAccel(a_lat, a_long, &p);
    ASSERT_EQ(p.Validate(), "");
    int capped = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double v = p.v_ref[i];
      EXPECT_LE(v * v * std::abs(SpeedCapCurvature(p, i)), a_lat + 1e-9) << seed << " " << i;
      EXPECT_LE(v, orig.v_ref[i]) << seed << " " << i;
      EXPECT_GE(v, std::min(kSpeedCapFloor, orig.v_ref[i])) << seed << " " << i;
      if (v < orig.v_ref[i]) ++capped;
    }
    for (std::size_t i = 0; i + 1 < p.size(); ++i) {
      const double dv2 = p.v_ref[i + 1] * p.v_ref[i + 1] - p.v_ref[i] * p.v_ref[i];
      EXPECT_LE(std::abs(dv2), 2.0 * a_long * (p.s[i + 1] - p.s[i]) + 1e-9) << seed << " " << i;
    }
    EXPECT_GT(capped, 0) << seed;  // the default paths do curve too tightly for 3 m/s^2 somewhere
    EXPECT_EQ(p.x, orig.x);        // geometry untouched
    EXPECT_EQ(p.s, orig.s);
  }
}

TEST(SpeedProfile, CircleIsCappedAtTheCorneringSpeed) {
  const double radius = 30.0, a_lat = 4.0;
  Path p = Circle(radius, 20.0);
  CapSpeedByLateralAccel(a_lat, 3.0, &p);
  const double v_corner = std::sqrt(a_lat * radius);
  // The polyline's curvature is the circle's to within the chord/arc ratio.
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(p.v_ref[i], v_corner, 1e-3 * v_corner) << i;
}

TEST(SpeedProfile, StraightLineIsUnchanged) {
  const Path orig = StraightLine(15.0);
  Path p = orig;
  CapSpeedByLateralAccel(2.0, 1.0, &p);
  EXPECT_EQ(p.v_ref, orig.v_ref);
}

TEST(SpeedProfile, ZeroLateralAccelIsANoOp) {
  for (std::uint64_t seed : {1u, 7u}) {
    const Path orig = Generated(seed);
    Path p = orig;
    CapSpeedByLateralAccel(0.0, 2.0, &p);
    EXPECT_EQ(p.v_ref, orig.v_ref);  // bit-identical
    CapSpeedByLateralAccel(-1.0, 2.0, &p);
    EXPECT_EQ(p.v_ref, orig.v_ref);
  }
}

TEST(SpeedProfile, NeverRaisesVRef) {
  // A profile that violates the acceleration bound both ways on a curve.
  Path p = Circle(50.0, 1.0);
  for (std::size_t i = 0; i < p.size(); ++i) p.v_ref[i] = i % 50 < 25 ? 2.0 : 25.0;
  const Path orig = p;
  CapSpeedByLateralAccel(5.0, 1.5, &p);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_LE(p.v_ref[i], orig.v_ref[i]) << i;
  // Slow stretches are left alone; the fast ones are capped.
  EXPECT_EQ(p.v_ref[10], 2.0);
  EXPECT_LT(p.v_ref[40], 25.0);
}

TEST(SpeedProfile, FloorKeepsTightTurnsMoving) {
  // A 20 m radius at 0.01 m/s^2 would allow 0.45 m/s; the floor keeps
  // 1 m/s, and never lifts a value that was already below it.
  Path p = Circle(20.0, 5.0);
  p.v_ref[0] = 0.5;
  CapSpeedByLateralAccel(0.01, 2.0, &p);
  EXPECT_EQ(p.v_ref[0], 0.5);
  for (std::size_t i = 1; i < p.size(); ++i) EXPECT_GE(p.v_ref[i], kSpeedCapFloor - 1e-12) << i;
}

TEST(SpeedProfile, NonPositiveLongAccelSkipsReachability) {
  Path p = Circle(30.0, 20.0);
  p.v_ref.back() = 0.5;  // an abrupt stop at the end
  CapSpeedByLateralAccel(4.0, 0.0, &p);
  EXPECT_NEAR(p.v_ref[p.size() / 2], std::sqrt(4.0 * 30.0), 1e-2);
  EXPECT_EQ(p.v_ref.back(), 0.5);
}

}  // namespace
}  // namespace pf
