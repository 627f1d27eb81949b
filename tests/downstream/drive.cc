// Links pathfollow::core: the same action as `deploy`, then the policy on
// test track 1 of the default config: tracks completed and average cte.
#include <cstdio>

#include "agent/policy.h"
#include "common/error.h"
#include "config/config.h"
#include "eval/evaluate.h"
#include "straight_road.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: drive POLICY.safetensors\n");
    return 2;
  }
  try {
    pf::PolicyController policy(argv[1]);
    const pf::Action a = policy.ActOnObservation(StraightRoadObservation());
    std::printf("%.9g %.9g\n", a[0], a[1]);
    pf::Config cfg;
    cfg.eval.tracks = 1;
    pf::PathFollowEnv env = pf::MakeEnv(cfg);
    const pf::EvalResult r = pf::EvaluateOnSeeds(policy, env, cfg.eval, /*keep_log=*/false);
    std::printf("%d %.6f\n", pf::CompletedTracks(r), r.average.avg_cte);
  } catch (const pf::Error& e) {
    std::fprintf(stderr, "drive: %s\n", e.what());
    return 1;
  }
  return 0;
}
