// Regression cases of the falsifier (tests/falsified/README.md,
// docs/safety.md): the worst tracks found for models/default. The policy
// alone leaves the road on each; under the runtime monitor with its MPC
// fallback it must complete every one.
#include <gtest/gtest.h>

#include "config/controller_factory.h"
#include "agent/policy.h"
#include "config/config.h"
#include "control/shield.h"
#include "eval/evaluate.h"
#include "support/golden.h"

namespace pf {
namespace {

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
  // The policy alone would not have made it, in the arithmetic the tracks
  // were found with; in another, it may survive a track by a hair and
  // the shield need not step in.
  if (test::ShippedArithmetic().exact) {
    EXPECT_GE(t.supervision.handovers, 1);
  }
}

TEST_P(FalsifiedTrack, ThePolicyAloneLeavesTheRoad) {
  // Only a build with the shipped results' arithmetic reproduces the
  // policy's closed loop exactly (support/golden.h); elsewhere a track may
  // be survived by a hair.
  if (!test::ShippedArithmetic().exact) GTEST_SKIP() << "other arithmetic than the shipped results' (see the note)";
  const Config cfg;
  PathFollowEnv env = MakeEnv(cfg);
  PolicyController policy(kPolicy, cfg.policy);
  const EvalResult r = EvaluateOnPath(policy, env, LoadTrack(), false);
  EXPECT_EQ(EndReasonName(r.tracks.front().metrics.end_reason), std::string("cte_exceeded"));
}

INSTANTIATE_TEST_SUITE_P(Default, FalsifiedTrack, ::testing::Values(1, 2, 3, 4, 5, 40, 41));

}  // namespace
}  // namespace pf
