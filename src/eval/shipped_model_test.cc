// The shipped policies (models/*/) still give the results committed beside
// them: a change to the environment, the perturbations, the projection, the
// networks or the policy file that alters what a published policy does fails
// here. Each case is a model folder and one of its evaluations; the
// evaluation's own config.toml (if it has one) says in which world it drove.
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "agent/policy.h"
#include "common/io.h"
#include "config/config.h"
#include "eval/evaluate.h"

namespace pf {
namespace {

struct ShippedEval {
  const char* model;  // folder under models/
  const char* eval;   // its evaluation folder
};

class ShippedModel : public ::testing::TestWithParam<ShippedEval> {};

// The build that wrote the files (Release, -march=native, no sanitizer)
// gives identical numbers: every per-track value is checked, the tolerance
// only allows for the file's 6 decimals. Any other build orders
// floating-point operations differently and the closed loop amplifies the
// last-digit differences: in a sanitizer build one track's max cte moved
// from 0.53 to 0.22 m while the averages moved by under 10 %. There the test
// checks the outcome — every track ends the same way — and the averages of
// the Table I row within 25 %.
#ifdef PATHFOLLOW_REFERENCE_BUILD
constexpr bool kReferenceBuild = true;
#else
constexpr bool kReferenceBuild = false;
#endif

TEST_P(ShippedModel, ReproducesItsCommittedTestTrackResults) {
  const std::string dir = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/" + GetParam().model;
  const std::string eval_dir = dir + "/" + GetParam().eval;
  const nlohmann::json want = nlohmann::json::parse(ReadFile(eval_dir + "/results.json"));
  Config cfg;
  LoadConfigFile(FileExists(eval_dir + "/config.toml") ? eval_dir + "/config.toml" : dir + "/config.toml", &cfg);
  ASSERT_EQ(cfg.Validate(), "");
  PolicyController policy(dir + "/policy.safetensors");
  PathFollowEnv env = MakeEnv(cfg);
  const EvalResult got = EvaluateOnSeeds(policy, env, cfg.eval, /*keep_log=*/false);
  ASSERT_EQ(got.tracks.size(), want["tracks"].size());
  for (std::size_t i = 0; i < got.tracks.size(); ++i) {
    const auto& w = want["tracks"][i];
    const TrackResult& g = got.tracks[i];
    EXPECT_EQ(EndReasonName(g.metrics.end_reason), w["end_reason"].get<std::string>()) << "track " << i + 1;
    if (!kReferenceBuild) continue;
    EXPECT_NEAR(g.metrics.avg_cte, w["avg_cte"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.max_cte, w["max_cte"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.avg_abs_dv, w["avg_abs_dv"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.max_abs_dv, w["max_abs_dv"].get<double>(), 2e-6) << "track " << i + 1;
    EXPECT_NEAR(g.metrics.completion_pct, w["completion_pct"].get<double>(), 2e-6) << "track " << i + 1;
  }
  if (kReferenceBuild) return;
  const auto& a = want["average"];
  for (const auto& [got_value, key] : {std::pair{got.average.avg_cte, "avg_cte"}, {got.average.max_cte, "max_cte"},
                                       {got.average.avg_abs_dv, "avg_abs_dv"},
                                       {got.average.max_abs_dv, "max_abs_dv"}})
    EXPECT_NEAR(got_value, a[key].get<double>(), 0.25 * a[key].get<double>()) << "average " << key;
}

INSTANTIATE_TEST_SUITE_P(Models, ShippedModel,
                         ::testing::Values(ShippedEval{"default", "eval"}, ShippedEval{"extended", "eval"},
                                           ShippedEval{"robust", "eval"},
                                           ShippedEval{"robust", "eval_delay"},
                                           ShippedEval{"robust", "eval_realistic"}),
                         [](const auto& info) {
                           return std::string(info.param.model) + "_" + info.param.eval;
                         });

}  // namespace
}  // namespace pf
