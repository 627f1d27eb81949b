#include "track/local_projection.h"

#include <cmath>

#include <gtest/gtest.h>

#include "support/test_paths.h"

namespace pf {
namespace {

TEST(MpcPath, WrapAngle) {
  EXPECT_NEAR(WrapAngle(0.0), 0.0, 1e-15);
  EXPECT_NEAR(WrapAngle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(-3 * M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(M_PI), M_PI, 1e-12);
  EXPECT_NEAR(WrapAngle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(WrapAngle(7.0), 7.0 - 2 * M_PI, 1e-12);
}

TEST(MpcPath, ProjectionIsSignedLeftPositive) {
  const Path p = testpaths::Straight(50, 5.0);
  const LocalProjection left = ProjectLocal(p, 10.3, 0.7, 0, 20.0);
  EXPECT_NEAR(left.lateral, 0.7, 1e-12);
  EXPECT_NEAR(left.s, 10.3, 1e-12);
  EXPECT_EQ(left.segment, 10u);
  EXPECT_NEAR(left.heading, 0.0, 1e-12);
  const LocalProjection right = ProjectLocal(p, 10.3, -0.4, 0, 20.0);
  EXPECT_NEAR(right.lateral, -0.4, 1e-12);
}

TEST(MpcPath, ProjectionExtendsTheLastSegmentBeyondTheEnd) {
  const Path p = testpaths::Straight(10, 5.0);
  const LocalProjection pr = ProjectLocal(p, 13.0, 0.5, 8, 100.0);
  EXPECT_EQ(pr.segment, 9u);
  EXPECT_NEAR(pr.s, 13.0, 1e-12);
  EXPECT_NEAR(pr.lateral, 0.5, 1e-12);  // not the distance to the end point
  EXPECT_NEAR(pr.v_ref, 5.0, 1e-12);
}

TEST(MpcPath, ProjectionSearchesOnlyItsWindow) {
  // A path that comes back: out along y = 0, back along y = 2. A point near
  // the return leg but searched from the start finds the outgoing leg.
  Path p;
  for (int i = 0; i <= 30; ++i) { p.x.push_back(i); p.y.push_back(0.0); }
  p.x.push_back(31); p.y.push_back(1.0);
  for (int i = 30; i >= 0; --i) { p.x.push_back(i); p.y.push_back(2.0); }
  p.v_ref.assign(p.x.size(), 3.0);
  p.ComputeArcLength();
  const LocalProjection pr = ProjectLocal(p, 5.0, 1.6, 3, 10.0);
  EXPECT_LT(pr.s, 10.0);
  EXPECT_NEAR(pr.lateral, 1.6, 1e-12);
}

TEST(MpcPath, CurvatureOfACircle) {
  for (double kappa : {0.1, -0.1, 1.0 / 7.0}) {
    const Path p = testpaths::Circle(kappa, 60.0, 5.0);
    EXPECT_NEAR(PathCurvature(p, 20.0, 1.5), kappa, 2e-3 * std::abs(kappa) + 1e-3) << kappa;
    const LocalProjection pr = ProjectLocal(p, p.x[20], p.y[20], 15, 30.0);
    EXPECT_NEAR(pr.curvature, kappa, 2e-3) << kappa;
  }
  EXPECT_NEAR(PathCurvature(testpaths::Straight(50, 5.0), 20.0, 1.5), 0.0, 1e-15);
}

TEST(MpcPath, SmoothHeadingIsContinuousAcrossVertices) {
  const double kappa = 0.1;
  const Path p = testpaths::Circle(kappa, 60.0, 5.0);
  // On the circle the tangent heading at arc length s is kappa * s; the
  // interpolated heading follows it, the polyline's jumps by kappa per metre.
  for (double s = 10.05; s < 12.0; s += 0.1) {
    const double phi = s * kappa;
    const double r = 1.0 / kappa;
    const LocalProjection pr = ProjectLocal(p, r * std::sin(phi), r * (1 - std::cos(phi)), 5, 20.0);
    EXPECT_NEAR(pr.heading_smooth, phi, 0.01) << s;
  }
}

}  // namespace
}  // namespace pf
