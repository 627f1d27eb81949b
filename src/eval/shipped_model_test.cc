// The shipped policy (models/default/) still gives the results committed
// beside it: a change to the environment, the projection, the networks or
// the policy file that alters what the published policy does fails here.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "agent/policy.h"
#include "common/io.h"
#include "config/config.h"
#include "eval/evaluate.h"

namespace pf {
namespace {

TEST(ShippedModel, ReproducesItsCommittedTestTrackResults) {
  const std::string dir = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default";
  const nlohmann::json want = nlohmann::json::parse(ReadFile(dir + "/eval/results.json"));
  Config cfg;
  LoadConfigFile(dir + "/config.toml", &cfg);
  PolicyController policy(dir + "/policy.safetensors");
  PathFollowEnv env(cfg.vehicle, cfg.env, cfg.path);
  const EvalResult got = EvaluateOnSeeds(policy, env, cfg.eval, /*keep_log=*/false);
  ASSERT_EQ(got.tracks.size(), want["tracks"].size());
  for (std::size_t i = 0; i < got.tracks.size(); ++i) {
    const auto& w = want["tracks"][i];
    const TrackResult& g = got.tracks[i];
    // Same machine kind and build flags give identical numbers; the
    // tolerance only allows for the 6 decimals of the file.
    EXPECT_NEAR(g.metrics.avg_cte, w["avg_cte"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.max_cte, w["max_cte"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.avg_abs_dv, w["avg_abs_dv"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.max_abs_dv, w["max_abs_dv"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.completion_pct, w["completion_pct"].get<double>(), 2e-6) << "track " << i + 1;
  }
}

}  // namespace
}  // namespace pf
