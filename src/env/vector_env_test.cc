#include "env/vector_env.h"

#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/rng.h"

namespace pf {
namespace {

PathFollowEnv MakeDefaultEnv() { return PathFollowEnv(VehicleParams{}, EnvParams{}, PathGenParams{}); }

// Numpy-like buffers for a VectorEnv's output.
struct Buffers {
  explicit Buffers(int n, int obs_size)
      : obs(static_cast<std::size_t>(n * obs_size)), reward(n), terminated(new bool[n]), truncated(new bool[n]),
        cte(n), v_ref(n), s(n), progress(n), end_reason(n), path_seed(n) {}
  std::vector<float> obs;
  std::vector<double> reward;
  std::unique_ptr<bool[]> terminated, truncated;
  std::vector<double> cte, v_ref, s, progress;
  std::vector<std::int8_t> end_reason;
  std::vector<std::uint64_t> path_seed;
  VectorEnvOutput out() {
    return {obs.data(), reward.data(), terminated.get(), truncated.get(), cte.data(), v_ref.data(),
            s.data(),   progress.data(), end_reason.data(), path_seed.data()};
  }
};

TEST(EpisodeSeeds, DrawsTrainingSeedsOnly) {
  EpisodeSeeds a(7), b(7);
  for (int i = 0; i < 1000; ++i) {
    const std::uint64_t s = a.Next();
    EXPECT_LT(s, kTestSeedBase);
    EXPECT_EQ(s, b.Next());
  }
}

// Environment i of a vector reset with seed s drives the episodes of one
// environment whose stream is seeded with s + i, across autoresets, bit for
// bit; with path_seeds = K the stream draws below K.
void ExpectSingleEnvironmentsWithNextStepAutoreset(const VectorEnvOptions& options) {
  const int n = 3;
  VectorEnv vec(n, MakeDefaultEnv, options);
  Buffers buf(n, vec.obs_size());
  const std::vector<std::uint64_t> seeds = {100, 101, 102};
  vec.Reset(seeds.data(), buf.out());

  std::vector<PathFollowEnv> single;
  std::vector<EpisodeSeeds> streams;
  single.reserve(n);
  for (int i = 0; i < n; ++i) {
    single.push_back(MakeDefaultEnv());
    streams.emplace_back(seeds[static_cast<std::size_t>(i)],
                         options.path_seeds > 0 ? options.path_seeds : kTestSeedBase);
    single.back().Reset(streams.back().Next());
  }
  std::vector<char> ended(n, 0);
  Rng rng(5);
  int autoresets = 0;
  for (int t = 0; t < 400; ++t) {
    std::vector<double> actions(2 * n);
    for (double& a : actions) a = rng.Uniform(-1.2, 1.2);
    vec.Step(actions.data(), buf.out());
    for (int i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      double reward = 0.0;
      bool term = false, trunc = false;
      if (ended[k]) {
        single[k].Reset(streams[k].Next());
        ended[k] = 0;
        ++autoresets;
      } else {
        const StepResult r = single[k].Step({actions[2 * k], actions[2 * k + 1]});
        reward = r.reward;
        term = r.terminated;
        trunc = r.truncated;
        ended[k] = r.done();
      }
      ASSERT_EQ(buf.reward[k], reward) << "t " << t << " env " << i;
      ASSERT_EQ(buf.terminated[k], term);
      ASSERT_EQ(buf.truncated[k], trunc);
      ASSERT_EQ(buf.cte[k], single[k].info().cte);
      if (options.path_seeds > 0) {
        ASSERT_LT(buf.path_seed[k], options.path_seeds);
      }
      std::vector<float> expected(static_cast<std::size_t>(vec.obs_size()));
      WriteAgentObservation(single[k], expected.data());
      ASSERT_EQ(0, std::memcmp(expected.data(), buf.obs.data() + k * expected.size(), expected.size() * 4));
    }
  }
  EXPECT_GT(autoresets, 3);  // random actions end episodes within 400 steps
}

TEST(VectorEnv, EachEnvironmentIsASingleEnvironmentWithNextStepAutoreset) {
  ExpectSingleEnvironmentsWithNextStepAutoreset(VectorEnvOptions{});
}

TEST(VectorEnv, CachedPathSeedsGiveTheEpisodesOfResetBySeed) {
  VectorEnvOptions options;
  options.path_seeds = 4;
  ExpectSingleEnvironmentsWithNextStepAutoreset(options);
  options.path_seeds = 2'000'000;
  EXPECT_THROW(VectorEnv(1, MakeDefaultEnv, options), Error);
}

TEST(VectorEnv, ANonFiniteActionStepsNothingAndNamesItsIndex) {
  VectorEnv vec(2, MakeDefaultEnv);
  Buffers buf(2, vec.obs_size());
  const std::vector<std::uint64_t> seeds = {1, 2};
  vec.Reset(seeds.data(), buf.out());
  const std::vector<float> before = buf.obs;
  const float actions[4] = {0.0f, 0.0f, 0.0f, std::numeric_limits<float>::quiet_NaN()};
  try {
    vec.Step(actions, buf.out());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("actions[1, 1]"), std::string::npos) << e.what();
  }
  EXPECT_EQ(vec.env(0).steps(), 0);
  EXPECT_EQ(buf.obs, before);
}

TEST(VectorEnv, StepBeforeResetIsAnError) {
  VectorEnv vec(1, MakeDefaultEnv);
  Buffers buf(1, vec.obs_size());
  const double actions[2] = {0.0, 0.0};
  EXPECT_THROW(vec.Step(actions, buf.out()), Error);
}

TEST(VectorEnv, ObservationCarriesTheActionHistory) {
  EnvParams ep;
  ep.action_history = 2;
  VectorEnv vec(1, [&] { return PathFollowEnv(VehicleParams{}, ep, PathGenParams{}); });
  ASSERT_EQ(vec.obs_size(), kObsSize + 4);
  Buffers buf(1, vec.obs_size());
  const std::uint64_t seed = 3;
  vec.Reset(&seed, buf.out());
  const double a1[2] = {0.25, -0.5};
  vec.Step(a1, buf.out());
  const double a2[2] = {2.0, 0.125};  // clipped to 1 in the history
  vec.Step(a2, buf.out());
  EXPECT_EQ(buf.obs[kObsSize + 0], 1.0f);
  EXPECT_EQ(buf.obs[kObsSize + 1], 0.125f);
  EXPECT_EQ(buf.obs[kObsSize + 2], 0.25f);
  EXPECT_EQ(buf.obs[kObsSize + 3], -0.5f);
}

}  // namespace
}  // namespace pf
