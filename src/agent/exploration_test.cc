#include "agent/exploration.h"

#include <cmath>

#include <gtest/gtest.h>

namespace pf {
namespace {

TEST(Exploration, UniformPhaseThenSinusoidalWithDecay) {
  TrainParams p;
  p.initial_explore_episodes = 3;
  Exploration e(p);
  Rng rng(1);
  e.BeginEpisode(0, rng);
  EXPECT_TRUE(e.uniform_phase());
  EXPECT_DOUBLE_EQ(e.amplitude(), 1.0);
  e.BeginEpisode(2, rng);
  EXPECT_TRUE(e.uniform_phase());
  e.BeginEpisode(3, rng);
  EXPECT_FALSE(e.uniform_phase());
  EXPECT_DOUBLE_EQ(e.amplitude(), std::pow(0.9996, 3));
  e.BeginEpisode(1000, rng);
  EXPECT_NEAR(e.amplitude(), std::pow(0.9996, 1000), 1e-15);
}

TEST(Exploration, UniformActionsCoverTheBox) {
  Rng rng(2);
  double lo = 1, hi = -1, sum = 0;
  for (int i = 0; i < 20000; ++i) {
    const Action a = Exploration::UniformAction(rng);
    for (double v : a) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      sum += v;
    }
  }
  EXPECT_LT(lo, -0.999);
  EXPECT_GT(hi, 0.999);
  EXPECT_NEAR(sum / 40000, 0.0, 0.02);
}

TEST(Exploration, NoiseIsTheEpisodesSinusoidWithoutSigma) {
  TrainParams p;
  p.initial_explore_episodes = 0;
  p.noise_sigma_scale = 0.0;  // deterministic part only
  p.noise_amp_scale = 0.2;
  Exploration e(p);
  Rng rng(3);
  e.BeginEpisode(10, rng);
  const EpisodeNoise& n = e.noise();
  EXPECT_GE(n.amp, 0.0);
  EXPECT_GE(n.omega, 0.0);
  EXPECT_EQ(n.sigma, 0.0);
  const double m = std::pow(0.9996, 10);
  for (double t : {0.0, 0.5, 3.0}) {
    const Action a = e.Explore({0.1, -0.2}, t, rng);
    EXPECT_NEAR(a[0], std::clamp(0.1 + m * n.amp * std::sin(n.omega * t + n.phi[0]), -1.0, 1.0), 1e-12);
    EXPECT_NEAR(a[1], std::clamp(-0.2 + m * n.amp * std::sin(n.omega * t + n.phi[1]), -1.0, 1.0), 1e-12);
  }
  // Parameters are kept for the whole episode and differ between episodes.
  const EpisodeNoise first = n;
  e.BeginEpisode(11, rng);
  EXPECT_NE(e.noise().phi[0], first.phi[0]);
}

TEST(Exploration, ActionsStayInBounds) {
  TrainParams p;
  p.initial_explore_episodes = 0;
  p.noise_amp_scale = 5.0;
  p.noise_sigma_scale = 5.0;
  Exploration e(p);
  Rng rng(4);
  for (int ep = 0; ep < 50; ++ep) {
    e.BeginEpisode(ep, rng);
    for (int k = 0; k < 100; ++k) {
      const Action a = e.Explore({0.9, -0.9}, 0.1 * k, rng);
      ASSERT_LE(std::abs(a[0]), 1.0);
      ASSERT_LE(std::abs(a[1]), 1.0);
    }
  }
}

}  // namespace
}  // namespace pf
