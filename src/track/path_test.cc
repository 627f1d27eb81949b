#include "track/path.h"

#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/rng.h"

namespace pf {
namespace {

std::string TempFile(const std::string& name, const std::string& content) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << content;
  return path;
}

TEST(PathGeneration, SameSeedSamePathDifferentSeedDifferentPath) {
  const VehicleParams vp;
  const PathGenParams gp;
  const Path a = GeneratePath(123, gp, vp), b = GeneratePath(123, gp, vp), c = GeneratePath(124, gp, vp);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.x[i], b.x[i]);
    ASSERT_EQ(a.y[i], b.y[i]);
    ASSERT_EQ(a.v_ref[i], b.v_ref[i]);
  }
  EXPECT_NE(a.x[100], c.x[100]);
}

TEST(PathGeneration, LengthSpacingAndSpeeds) {
  const VehicleParams vp;
  const PathGenParams gp;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Path p = GeneratePath(seed, gp, vp);
    EXPECT_EQ(p.Validate(), "");
    EXPECT_EQ(p.size(), 401u) << "waypoints at 0, 1, ..., 400 m of driven arc length";
    // Chords of a curved trajectory are a little shorter than its arc.
    EXPECT_LE(p.length(), 400.0 + 1e-9);
    EXPECT_GT(p.length(), 398.0);
    for (std::size_t i = 1; i < p.size(); ++i) {
      const double d = p.s[i] - p.s[i - 1];
      ASSERT_LE(d, 1.0 + 1e-9);
      ASSERT_GT(d, 0.95);
    }
    // v_avg ~ U(3, 20); the speed stays near v_avg (a <= 0 only above it).
    for (double v : p.v_ref) {
      ASSERT_GT(v, 3.0 - 0.2 - 1e-9);
      ASSERT_LT(v, 20.0 + 8.0);
    }
  }
}

TEST(PathGeneration, FirstStepsFollowTheModel) {
  // With no steering noise and no acceleration range the path is a straight
  // line at v_avg along +x.
  VehicleParams vp;
  PathGenParams gp;
  gp.steer_req_max_deg = 0.0;
  gp.accel_req_max = 0.0;
  gp.length = 50.0;
  const Path p = GeneratePath(5, gp, vp);
  ASSERT_EQ(p.size(), 51u);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_NEAR(p.x[i], static_cast<double>(i), 1e-9);
    EXPECT_NEAR(p.y[i], 0.0, 1e-12);
    EXPECT_NEAR(p.v_ref[i], p.v_ref[0], 1e-12);
  }
}

// Walks a point forward along the paths of seeds 0..19 in random steps of
// up to 2.5 m of arc length, calling visit(path, tracker, s) at each; the
// visitor places the point and updates the tracker.
template <typename Visit>
void WalkGeneratedPaths(Rng* rng, const Visit& visit, double beyond_end = 0.0) {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Path p = GeneratePath(seed, PathGenParams{}, VehicleParams{});
    PathTracker tracker(&p);
    double s_true = 0.0;
    while (s_true < p.length() + beyond_end) {
      s_true += rng->Uniform(0.0, 2.5);
      visit(p, tracker, s_true);
    }
  }
}

TEST(PathTracker, MatchesBruteForceNearestPoint) {
  Rng rng(99);
  int compared = 0;
  WalkGeneratedPaths(&rng, [&](const Path& p, PathTracker& tracker, double s_true) {
    // A point with a lateral offset, like a car.
    double px, py;
    p.PointAt(s_true, &px, &py);
    const double h = p.HeadingAt(s_true);
    const double off = rng.Uniform(-0.6, 0.6);
    px += -std::sin(h) * off;
    py += std::cos(h) * off;
    const Projection& got = tracker.Update(px, py);
    Projection best;
    best.cte = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i + 1 < p.size(); ++i) {
      const Projection c = PathTracker::ProjectOnSegment(p, i, px, py);
      if (c.cte < best.cte) best = c;
    }
    // Where the path comes back near itself the global nearest point can
    // be elsewhere; the forward search must then not jump there.
    if (std::abs(best.s - s_true) > 5.0) return;
    ++compared;
    ASSERT_NEAR(got.cte, best.cte, 1e-9) << "s " << s_true;
    ASSERT_NEAR(got.s, best.s, 1e-6);
    ASSERT_NEAR(got.v_ref, p.VRefAt(got.s), 1e-9);
  });
  EXPECT_GT(compared, 5000);
}

// Update skips segments that are clearly farther than the best one so far
// without projecting them; it must choose exactly what projecting every
// segment of its window chooses, ties and near-ties included.
TEST(PathTracker, SkippingFartherSegmentsChoosesWhatProjectingAllWould) {
  Rng rng(17);
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  int ties = 0, steps = 0, past_end = 0;
  WalkGeneratedPaths(&rng, [&](const Path& p, PathTracker& tracker, double s_true) {
    double px, py;
    const std::size_t k = std::min(p.SegmentAt(s_true) + 1, p.size() - 2);
    if (rng.Uniform01() < 0.3) {
      // On the bisector of the corner at waypoint k, equally far from both
      // segments that meet there.
      const double h0 = std::atan2(p.y[k] - p.y[k - 1], p.x[k] - p.x[k - 1]);
      const double h1 = std::atan2(p.y[k + 1] - p.y[k], p.x[k + 1] - p.x[k]);
      const double bisector = 0.5 * (h0 + h1) + 0.5 * M_PI, off = rng.Uniform(-0.5, 0.5);
      px = p.x[k] + off * std::cos(bisector);
      py = p.y[k] + off * std::sin(bisector);
      ++ties;
    } else if (rng.Uniform01() < 0.1) {
      px = p.x[k];  // on a waypoint: zero distance
      py = p.y[k];
    } else {
      // Near the path, and up to 5 m past its end (where cte is measured
      // across the last segment's direction).
      p.PointAt(s_true, &px, &py);
      const double past = std::max(0.0, s_true - p.length()), h = p.HeadingAt(p.length());
      px += past * std::cos(h) + rng.Uniform(-0.6, 0.6);
      py += past * std::sin(h) + rng.Uniform(-0.6, 0.6);
      past_end += past > 0.0;
    }
    const PathTracker::Window w = tracker.SearchWindow(px, py);
    Projection best = PathTracker::ProjectOnSegment(p, w.first, px, py);
    for (std::size_t i = w.first + 1; i + 1 < p.size(); ++i) {
      if (i > w.first + 2 && p.s[i] > w.s_end) break;
      const Projection c = PathTracker::ProjectOnSegment(p, i, px, py);
      if (c.cte < best.cte) best = c;
    }
    const Projection& got = tracker.Update(px, py);
    ASSERT_EQ(got.segment, best.segment) << "step " << steps;
    ASSERT_TRUE(same(got.cte, best.cte) && same(got.s, best.s) && same(got.t, best.t) && same(got.v_ref, best.v_ref));
    ++steps;
  }, /*beyond_end=*/5.0);
  EXPECT_GT(ties, 1000);
  EXPECT_GT(past_end, 20);
}

// Waypoints (0,0), (1,0), (2,0) at 1 m/s.
Path TwoMetreLine() {
  Path p;
  p.x = {0, 1, 2};
  p.y = {0, 0, 0};
  p.v_ref = {1, 1, 1};
  p.ComputeArcLength();
  return p;
}

TEST(PathTracker, ReachesTheEnd) {
  const Path p = TwoMetreLine();
  PathTracker t(&p);
  EXPECT_FALSE(t.Update(1.5, 0.3).at_end());
  EXPECT_NEAR(t.projection().cte, 0.3, 1e-12);
  EXPECT_TRUE(t.Update(2.1, 0.0).at_end());
  EXPECT_DOUBLE_EQ(t.projection().s, 2.0);
}

// The step that reaches the end overshoots it; the overshoot along the path
// is not cross-track error: past the end, cte is the distance to the last
// segment's line (here 0.2 m, not hypot(1.5, 0.2)).
TEST(PathTracker, OvershootPastTheEndIsNotCrossTrackError) {
  const Path p = TwoMetreLine();
  PathTracker t(&p);
  t.Update(1.5, 0.0);
  const Projection& end = t.Update(3.5, -0.2);
  EXPECT_TRUE(end.at_end());
  EXPECT_NEAR(end.cte, 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(end.s, 2.0);
  // Before the first waypoint the distance is still to the polyline.
  EXPECT_NEAR(PathTracker::ProjectOnSegment(p, 0, -0.3, 0.4).cte, 0.5, 1e-12);
}

TEST(PathCsv, RoundTrip) {
  const Path p = GeneratePath(3, PathGenParams{}, VehicleParams{});
  const std::string f = ::testing::TempDir() + "/roundtrip.csv";
  SavePathCsv(p, f);
  const Path q = LoadPathCsv(f);
  ASSERT_EQ(q.size(), p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_EQ(q.x[i], p.x[i]);
    ASSERT_EQ(q.y[i], p.y[i]);
    ASSERT_EQ(q.v_ref[i], p.v_ref[i]);
  }
}

void ExpectLoadError(const std::string& content, const std::string& needle) {
  const std::string f = TempFile("bad.csv", content);
  try {
    LoadPathCsv(f);
    FAIL() << "expected an error containing '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(PathCsv, MalformedFilesNameTheLine) {
  ExpectLoadError("x,y,v_ref\n0,0,1\n1,0\n", "bad.csv:3: expected 3");
  ExpectLoadError("x,y,v_ref\n0,0,1\n1,abc,1\n", ":3: column 2 'abc' is not a number");
  ExpectLoadError("x,y,v_ref\n0,0,1\n1,0,0\n", ":3: v_ref 0 is not in [0.1, 100] m/s");
  ExpectLoadError("x,y,v_ref\n0,0,1\n1,0,1e-300\n", ":3: v_ref 1e-300 is not in [0.1, 100] m/s");
  ExpectLoadError("x,y,v_ref\n0,0,1\n1,0,1e6\n", ":3: v_ref 1e6 is not in [0.1, 100] m/s");
  ExpectLoadError("x,y,v_ref\n0,0,1\n1e300,0,1\n", ":3: x 1e300, y 0: coordinates must be within 1000000 m");
  ExpectLoadError("x,y,v_ref\n0,0,1\n1,0,5e-324\n", ":3: column 3 '5e-324' is not a finite number that a double holds");
  ExpectLoadError("x,y,v_ref\n0,0,1\n0,0,1\n", ":3: waypoint repeats");
  ExpectLoadError("x,y,v_ref\n0,0,1\n1,0,nan\n", ":3: column 3 'nan' is not a finite number that a double holds");
  ExpectLoadError("a,b,c\n0,0,1\n", ":1: the header 'a,b,c' has no column 'x'");
  ExpectLoadError("x,y,x,v_ref\n0,0,1,1\n", ":1: the header 'x,y,x,v_ref' names column 'x' twice");
  ExpectLoadError("x,y,v_ref\n0,0,1\n", "at least 2 waypoints");
  ExpectLoadError("", "empty file");
  ExpectLoadError("x,y,v_ref\n0,0,1\n1,0,1,5\n", ":3: expected 3 comma-separated values as in the header, got 4");
  ExpectLoadError("x,y,v_ref\n0,0,1\n1,,1\n", ":3: column 2 is empty");
}

// What spreadsheets and pandas write: named columns in any order, an index
// column, a UTF-8 byte-order mark, CRLF or CR line ends.
TEST(PathCsv, AcceptsTheFilesToolsWrite) {
  const std::vector<std::string> files = {
      ",x,y,v_ref\n0,0,0,5\n1,1,0,6\n",       // pandas' to_csv with its index
      "v_ref,y,x\n5,0,0\n6,0,1\n",            // any order
      "\xEF\xBB\xBFx,y,v_ref\r\n0,0,5\r\n1,0,6\r\n",  // Excel "CSV UTF-8", CRLF
      "x,y,v_ref\r0,0,5\r1,0,6\r",             // CR only
      "x,y,v_ref,note\n0,0,5,start\n1,0,6,end\n",  // an extra column
  };
  for (const std::string& content : files) {
    const Path p = LoadPathCsv(TempFile("tools.csv", content));
    ASSERT_EQ(p.size(), 2u) << content;
    EXPECT_EQ(p.x[1], 1.0) << content;
    EXPECT_EQ(p.y[1], 0.0) << content;
    EXPECT_EQ(p.v_ref[0], 5.0) << content;
    EXPECT_EQ(p.v_ref[1], 6.0) << content;
  }
}

TEST(PathCsv, MissingFileIsAClearError) {
  try {
    LoadPathCsv("/nonexistent/path.csv");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/path.csv"), std::string::npos);
  }
}

TEST(PathCsv, CommentsAndBlankLinesAreSkipped) {
  const Path p = LoadPathCsv(TempFile("ok.csv", "# my path\nx, y, v_ref\n\n0,0,2\n3,4,2\n"));
  ASSERT_EQ(p.size(), 2u);
  EXPECT_DOUBLE_EQ(p.length(), 5.0);
  EXPECT_DOUBLE_EQ(p.ReferenceTime(), 2.5);
}

}  // namespace
}  // namespace pf
