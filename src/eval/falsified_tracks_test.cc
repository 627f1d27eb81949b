// Regression cases of the falsifier (tests/falsified/README.md,
// docs/safety.md): the worst tracks found for models/default. The policy
// alone leaves the road on each; under the runtime monitor with its MPC
// fallback it must complete every one.
#include <gtest/gtest.h>

#include "agent/policy.h"
#include "config/config.h"
#include "control/shield.h"
#include "eval/evaluate.h"

namespace pf {
namespace {

#ifdef PATHFOLLOW_REFERENCE_BUILD
constexpr bool kReferenceBuild = true;
#else
constexpr bool kReferenceBuild = false;
#endif

const std::string kPolicy = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/policy.safetensors";

class FalsifiedTrack : public ::testing::TestWithParam<int> {
 protected:
  Path LoadTrack() const {
    return LoadPathCsv(std::string(PATHFOLLOW_SOURCE_DIR) + "/tests/falsified/default_rank_" +
                       std::to_string(GetParam()) + ".csv");
  }
};

TEST_P(FalsifiedTrack, TheShieldedPolicyCompletesIt) {
  const Config cfg;
  PathFollowEnv env = MakeEnv(cfg);
  std::unique_ptr<Controller> shielded = MakeShieldedPolicy(kPolicy, cfg);
  const EvalResult r = EvaluateOnPath(*shielded, env, LoadTrack(), false);
  const TrackResult& t = r.tracks.front();
  EXPECT_EQ(EndReasonName(t.metrics.end_reason), std::string("path_completed"))
      << "at " << t.metrics.completion_pct << " % of the path";
  EXPECT_LT(t.metrics.max_cte, cfg.env.cte_terminate);
  EXPECT_GE(t.supervision.handovers, 1);  // the policy alone would not have made it
}

TEST_P(FalsifiedTrack, ThePolicyAloneLeavesTheRoad) {
  // Only the reference build reproduces the policy's closed loop exactly
  // (eval/shipped_model_test.cc explains); elsewhere a track may be
  // survived by a hair.
  if (!kReferenceBuild) GTEST_SKIP() << "not the reference build";
  const Config cfg;
  PathFollowEnv env = MakeEnv(cfg);
  PolicyController policy(kPolicy, cfg.policy);
  const EvalResult r = EvaluateOnPath(policy, env, LoadTrack(), false);
  EXPECT_EQ(EndReasonName(r.tracks.front().metrics.end_reason), std::string("cte_exceeded"));
}

INSTANTIATE_TEST_SUITE_P(Default, FalsifiedTrack, ::testing::Values(1, 2, 3, 4, 5, 63, 64));

}  // namespace
}  // namespace pf
