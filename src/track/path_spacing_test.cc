#include <cmath>

#include <gtest/gtest.h>

#include "track/path.h"

namespace pf {
namespace {

Path Circle(double radius, double spacing, double v) {
  Path p;
  const int n = static_cast<int>(2.0 * M_PI * radius / spacing);
  for (int i = 0; i <= n; ++i) {
    const double a = i * spacing / radius;
    p.x.push_back(radius * std::sin(a));
    p.y.push_back(radius - radius * std::cos(a));
    p.v_ref.push_back(v + i);  // a ramp, to see the interpolation
  }
  p.ComputeArcLength();
  return p;
}

TEST(PathSpacing, APathAtTheSpacingIsKeptBitForBit) {
  const Path p = Circle(50.0, 1.0, 8.0);  // chords of 0.99997 m: within 1 %
  const SpacedPath s = AtWaypointSpacing(p, 1.0);
  EXPECT_FALSE(s.resampled);
  EXPECT_EQ(s.path.x, p.x);
  EXPECT_EQ(s.path.y, p.y);
  EXPECT_EQ(s.path.v_ref, p.v_ref);
  EXPECT_NEAR(s.median_spacing, 1.0, 1e-3);
}

TEST(PathSpacing, ACoarsePathIsResampledByArcLengthKeepingItsEnd) {
  const Path p = Circle(50.0, 5.0, 8.0);
  const SpacedPath s = AtWaypointSpacing(p, 1.0);
  ASSERT_TRUE(s.resampled);
  EXPECT_NEAR(s.median_spacing, 5.0, 0.01);  // chords of 4.998 m
  const Path& r = s.path;
  EXPECT_TRUE(r.Validate().empty()) << r.Validate();
  // Every waypoint on the given polyline, 1 m of its arc length apart.
  ASSERT_GT(r.size(), 300u);
  for (std::size_t i = 0; i + 2 < r.size(); ++i) EXPECT_NEAR(r.s[i + 1] - r.s[i], 1.0, 2e-3) << i;
  EXPECT_DOUBLE_EQ(r.x.front(), p.x.front());
  EXPECT_DOUBLE_EQ(r.x.back(), p.x.back());
  EXPECT_DOUBLE_EQ(r.y.back(), p.y.back());
  EXPECT_NEAR(r.length(), p.length(), 1e-3 * p.length());  // its corners cut by less than a spacing
  // v_ref interpolated along the arc: waypoint 7 is about 2/5 of the way from
  // given waypoint 1 to 2.
  EXPECT_NEAR(r.v_ref[7], 9.0 + 0.4, 1e-3);
  // A finer path is resampled too (the policies see a fixed number of waypoints).
  EXPECT_TRUE(AtWaypointSpacing(Circle(50.0, 0.25, 8.0), 1.0).resampled);
}

TEST(PathSpacing, AShortLastSegmentDoesNotCountAsAnotherSpacing) {
  Path p;
  for (double x : {0.0, 1.0, 2.0, 3.0, 3.4}) p.x.push_back(x), p.y.push_back(0.0), p.v_ref.push_back(5.0);
  p.ComputeArcLength();
  EXPECT_FALSE(AtWaypointSpacing(p, 1.0).resampled);
  p.x.back() = 4.5;  // a last segment longer than the spacing
  p.ComputeArcLength();
  EXPECT_TRUE(AtWaypointSpacing(p, 1.0).resampled);
}

}  // namespace
}  // namespace pf
