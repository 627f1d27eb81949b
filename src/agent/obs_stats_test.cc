// Observation statistics (control/obs_stats.h): computed right, saved in the
// policy file and read back exactly, refused when malformed, and optional.
#include "control/obs_stats.h"

#include "agent/replay_obs_stats.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "agent/ddpg_learner.h"
#include "agent/policy.h"
#include "agent/policy_file.h"
#include "agent/replay_buffer.h"
#include "common/error.h"

namespace pf {
namespace {

// Observation n has every feature equal to n (n = 0..count-1).
ObsStats Ramp(std::size_t count) {
  return ComputeObsStats(count, [](std::size_t n, Observation* o) { o->fill(static_cast<double>(n)); }, "ramp");
}

TEST(ObsStats, MomentsBoundsAndDistanceQuantiles) {
  const ObsStats s = Ramp(1001);
  EXPECT_EQ(s.count, 1001);
  for (int i = 0; i < kObsSize; ++i) {
    EXPECT_EQ(s.min[i], 0.0);
    EXPECT_EQ(s.max[i], 1000.0);
    EXPECT_DOUBLE_EQ(s.mean[i], 500.0);
    EXPECT_NEAR(s.stddev[i], std::sqrt((1001.0 * 1001.0 - 1.0) / 12.0), 1e-9);
  }
  // Every feature has the same z-score, so d = |n - 500| / std.
  EXPECT_NEAR(s.distance_max, 500.0 / s.stddev[0], 1e-9);
  EXPECT_LE(s.distance_p99, s.distance_p999);
  EXPECT_LE(s.distance_p999, s.distance_max);
  Observation far;
  far.fill(2000.0);
  EXPECT_EQ(FirstFeatureOutside(s, far, 0.5), 0);
  EXPECT_EQ(FirstFeatureOutside(s, far, 1.0), -1);  // within max + 1 x range
  EXPECT_GT(ObsDistance(s, far), s.distance_max);
  EXPECT_THROW(Ramp(0), Error);
}

TEST(ObsStats, FromAReplayBufferInRawUnits) {
  ReplayBuffer buffer(10, kObsSize, 2);
  ObsScaling scaling;
  float obs[kObsSize], act[2] = {0.f, 0.f};
  for (int n = 0; n < 4; ++n) {
    Observation raw;
    raw.fill(n + 1.0);
    scaling.Apply(raw, obs);
    buffer.Add(obs, act, 0.f, obs, false);
  }
  const ObsStats s = ObsStatsFromReplayBuffer(buffer, scaling);
  EXPECT_EQ(s.count, 4);
  for (int i = 0; i < kObsSize; ++i) {
    EXPECT_NEAR(s.min[i], 1.0, 1e-6) << ObsFeatureName(i);
    EXPECT_NEAR(s.max[i], 4.0, 1e-6) << ObsFeatureName(i);
  }
  EXPECT_EQ(ObsStatsFromReplayBuffer(ReplayBuffer(10, kObsSize, 2), scaling).count, 0);
}

TEST(ObsStats, JsonRoundTripIsExact) {
  const ObsStats s = Ramp(37);
  const ObsStats t = ParseObsStats(ObsStatsToJson(s), "test");
  EXPECT_EQ(t.source, s.source);
  EXPECT_EQ(t.count, s.count);
  EXPECT_EQ(t.min, s.min);
  EXPECT_EQ(t.max, s.max);
  EXPECT_EQ(t.mean, s.mean);
  EXPECT_EQ(t.stddev, s.stddev);
  EXPECT_EQ(t.distance_max, s.distance_max);
}

TEST(ObsStats, MalformedStatisticsAreRefusedNamingTheKey) {
  nlohmann::json good = nlohmann::json::parse(ObsStatsToJson(Ramp(5)));
  auto refused = [&](const std::function<void(nlohmann::json&)>& edit, const std::string& needle) {
    nlohmann::json j = good;
    edit(j);
    try {
      ParseObsStats(j.dump(), "policy.safetensors: obs_stats");
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  refused([](nlohmann::json& j) { j["min"].erase(0); }, "'min' must be an array of 77");
  refused([](nlohmann::json& j) { j["std"][3] = "x"; }, "std[3]");
  refused([](nlohmann::json& j) { j["std"][4] = -1.0; }, "negative");
  refused([](nlohmann::json& j) { j["mean"][0] = 99.0; }, "not within [min, max]");
  refused([](nlohmann::json& j) { j["extra"] = 1; }, "unknown key 'extra'");
  refused([](nlohmann::json& j) { j.erase("count"); }, "'count' is missing");
  refused([](nlohmann::json& j) { j["distance"]["p99"] = 1e9; }, "p99 <= p999 <= max");
  EXPECT_THROW(ParseObsStats("{\"count\": 1, \"count\": 2}", "x"), Error);  // duplicate key
}

TEST(ObsStats, PolicyFileKeepsThemAndLoadsWithout) {
  LearnerParams p;
  p.hidden = 16;
  const NetworkShape shape = NetworkShape::From(p, kObsSize);
  DdpgLearner learner(p, shape, 3);
  PolicySettings settings;
  settings.actor = shape.actor_settings();
  // Without statistics: as before, no metadata key.
  const TensorFile plain = ExportPolicy(learner.ActorTensors(), settings, "# config\n");
  EXPECT_EQ(plain.metadata.count("obs_stats"), 0u);
  EXPECT_FALSE(PolicySettingsFrom(DecodeSafetensors(EncodeSafetensors(plain), "plain"), "plain").obs_stats);
  // With them: read back exactly, the weights untouched.
  settings.obs_stats = Ramp(11);
  const TensorFile with = ExportPolicy(learner.ActorTensors(), settings, "# config\n");
  const TensorFile back = DecodeSafetensors(EncodeSafetensors(with), "with");
  const PolicySettings read = PolicySettingsFrom(back, "with");
  ASSERT_TRUE(read.obs_stats);
  EXPECT_EQ(read.obs_stats->max, settings.obs_stats->max);
  ASSERT_EQ(back.tensors.size(), plain.tensors.size());
  for (const nn::Tensor& t : plain.tensors) {
    ASSERT_NE(back.Find(t.name), nullptr) << t.name;
    EXPECT_EQ(back.Find(t.name)->data, t.data) << t.name;
  }
  // Damaged statistics make the file unloadable, naming it.
  TensorFile bad = with;
  bad.metadata["obs_stats"] = "{}";
  EXPECT_THROW(PolicySettingsFrom(bad, "bad.safetensors"), Error);
}

}  // namespace
}  // namespace pf
