#include "env/episode_path.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "common/rng.h"
#include "env/env.h"

namespace pf {
namespace {

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Steers towards the look-ahead point `aim` and holds speed_ratio * v_ref,
// from the observation alone (a controller would finish the path).
Action DriveFromObservation(const Observation& o, int aim, double speed_ratio, const VehicleParams& vp) {
  const double fwd = o[2 * aim], left = o[2 * aim + 1];
  const double curvature = 2.0 * left / std::max(fwd * fwd + left * left, 1e-6);
  const double steer = std::atan(curvature * vp.wheelbase) / vp.max_steer();
  const double v = o[75], v_ref = v - o[50 + aim];
  const double accel = (speed_ratio * v_ref - v) / (vp.max_accel * vp.dt);
  return {std::clamp(steer, -1.0, 1.0), std::clamp(accel, -1.0, 1.0)};
}

struct Driving {
  const char* name;
  double speed_ratio;  // < 0: random actions
  EnvParams env;
  PerturbParams perturb;
  VehicleParams vehicle;
};

// An environment that generates its path on demand and one given the finished
// path, driven by the same actions: every number of every step is the same.
TEST(EpisodePath, OnDemandGenerationChangesNoNumberOfAnEpisode) {
  const PathGenParams gp;
  Driving plain{"random actions", -1.0, EnvParams{}, PerturbParams{}, VehicleParams{}};
  Driving tracking{"tracking to the end", 1.0, EnvParams{}, PerturbParams{}, VehicleParams{}};
  Driving slow{"slow: time limit", 0.4, EnvParams{}, PerturbParams{}, VehicleParams{}};
  Driving noisy{"noisy, delayed, extended look-ahead", 1.0, EnvParams{}, PerturbParams{}, VehicleParams{}};
  // Steps of 0.6 s move the car further than the look-ahead reaches: the
  // projection's search window asks for more.
  Driving coarse{"coarse steps", 1.0, EnvParams{}, PerturbParams{}, VehicleParams{}};
  coarse.vehicle.dt = 0.6;
  coarse.env.cte_terminate = 20.0;
  noisy.env.lookahead_past_end = "extend";
  noisy.env.action_history = 3;
  noisy.perturb.pose_noise = 0.1;
  noisy.perturb.heading_noise = 0.01;
  noisy.perturb.action_delay = 0.1;
  int ends[5] = {0, 0, 0, 0, 0};
  for (const Driving& d : {plain, tracking, slow, noisy, coarse}) {
    const VehicleParams& vp = d.vehicle;
    PathFollowEnv lazy(vp, d.env, gp, d.perturb), given(vp, d.env, gp, d.perturb);
    Rng actions(7);
    for (std::uint64_t seed = 0; seed < 12; ++seed) {
      const std::string where = std::string(d.name) + ", seed " + std::to_string(seed);
      lazy.Reset(seed);
      given.Reset(GeneratePath(seed, gp, vp), seed);
      for (int step = 0; !lazy.done(); ++step) {
        const Action a = d.speed_ratio < 0 ? Action{actions.Uniform(-1, 1), actions.Uniform(-1, 1)}
                                           : DriveFromObservation(lazy.observation(), 4, d.speed_ratio, vp);
        const StepResult r = lazy.Step(a), q = given.Step(a);
        ASSERT_TRUE(SameBits(r.reward, q.reward)) << where << ", step " << step;
        ASSERT_EQ(r.terminated, q.terminated) << where;
        ASSERT_EQ(r.truncated, q.truncated) << where;
        ASSERT_EQ(r.info.end_reason, q.info.end_reason) << where;
        for (double StepInfo::*f : {&StepInfo::cte, &StepInfo::v_ref, &StepInfo::s, &StepInfo::progress})
          ASSERT_TRUE(SameBits(r.info.*f, q.info.*f)) << where << ", step " << step;
        for (std::size_t k = 0; k < lazy.observation().size(); ++k)
          ASSERT_TRUE(SameBits(lazy.observation()[k], given.observation()[k])) << where << ", obs " << k;
        ASSERT_TRUE(SameBits(lazy.state().x, given.state().x)) << where;
      }
      ++ends[static_cast<int>(lazy.info().end_reason)];
      ASSERT_EQ(lazy.time_limit_steps(), given.time_limit_steps()) << where;
    }
  }
  // The drivings reach every way an episode ends but stopping.
  EXPECT_GT(ends[static_cast<int>(EndReason::kCteExceeded)], 0);
  EXPECT_GT(ends[static_cast<int>(EndReason::kPathCompleted)], 0);
  EXPECT_GT(ends[static_cast<int>(EndReason::kTimeLimit)], 0);
}

TEST(EpisodePath, ProvidesWhatIsAskedAndFinishesAsGeneratePath) {
  const VehicleParams vp;
  const PathGenParams gp;
  EpisodePath path(gp, vp, 1.5);
  Rng sizes(5);
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    path.Generate(seed);
    std::size_t asked = 3;
    for (int k = 0; k < 6; ++k) {
      asked += sizes.Below(40);
      path.Provide(asked);
      ASSERT_GE(path.partial().size(), std::min<std::size_t>(asked, 401));
    }
    if (asked + 8 < 401) {
      EXPECT_TRUE(path.generating()) << "a reader's needs, not the whole path";
      EXPECT_LT(path.partial().size(), 401u);
    }
    const Path& whole = path.Complete();
    const Path expected = GeneratePath(seed, gp, vp);
    ASSERT_FALSE(path.generating());
    ASSERT_EQ(whole.size(), expected.size());
    for (std::size_t i = 0; i < whole.size(); ++i)
      for (const std::vector<double> Path::*f : {&Path::x, &Path::y, &Path::v_ref, &Path::s})
        ASSERT_TRUE(SameBits((whole.*f)[i], (expected.*f)[i])) << "seed " << seed << ", waypoint " << i;
    EXPECT_EQ(path.time_limit_steps(),
              static_cast<int>(std::ceil(1.5 * expected.ReferenceTime() / vp.dt)));
  }
}

TEST(EpisodePath, SpeedCapGeneratesTheWholePathAtOnce) {
  const VehicleParams vp;
  PathGenParams gp;
  gp.max_lateral_accel = 3.0;
  EpisodePath path(gp, vp, 1.5);
  path.Generate(4);
  EXPECT_FALSE(path.generating());
  const Path whole = GeneratePath(4, gp, vp);
  ASSERT_EQ(path.partial().size(), whole.size());
  for (std::size_t i = 0; i < whole.size(); ++i) ASSERT_TRUE(SameBits(path.partial().v_ref[i], whole.v_ref[i]));
}

}  // namespace
}  // namespace pf
