// Does a trained policy leave reward on the table in speed tracking?
//
//   speed_probe POLICY.safetensors [--tracks N] [K ...]
//
// Drives N tracks (default 100) with the policy alone (K = 0) and with a
// proportional speed correction added to its acceleration,
//   a[1] <- clip(a[1] - K * (v - v_ref_0) / max_accel),
// where v - v_ref_0 is the observation's speed error at the next waypoint,
// and prints the mean reward per step, cte, |dv| and completed tracks. If a
// K > 0 earns more reward than K = 0, the policy's speed error is a
// shortfall of learning, not the optimum of the reward it was trained on.
// The tracks are validation-range tracks (kValidationSeedBase + 1000 + i):
// neither training episodes, nor the validation tracks training selects on,
// nor test tracks. A diagnostic for docs/training.md, not a controller.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "agent/policy.h"
#include "train/trainer.h"
#include "common/error.h"
#include "eval/evaluate.h"

namespace {

class SpeedCorrected : public pf::Controller {
 public:
  SpeedCorrected(pf::PolicyController& policy, double k) : policy_(policy), k_(k) {}
  std::string name() const override { return "ddpg+speed_p"; }
  void Reset(const pf::ControlInput& in) override { policy_.Reset(in); }
  pf::Action Act(const pf::ControlInput& in) override {
    pf::Action a = policy_.Act(in);
    const double dv_next = in.observation[2 * pf::kLookaheadWaypoints];
    a[1] = std::clamp(a[1] - k_ * dv_next / in.vehicle.max_accel, -1.0, 1.0);
    return a;
  }

 private:
  pf::PolicyController& policy_;
  double k_;
};

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc < 2) throw pf::Error("usage: speed_probe POLICY.safetensors [--tracks N] [K ...]");
    pf::PolicyController policy(argv[1]);
    int tracks = 100;
    std::vector<double> gains;
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--tracks" && i + 1 < argc) {
        tracks = std::atoi(argv[++i]);
      } else {
        char* end = nullptr;
        const double k = std::strtod(a.c_str(), &end);
        if (end == a.c_str() || *end != '\0' || k < 0) throw pf::Error("speed_probe: not a gain >= 0: " + a);
        gains.push_back(k);
      }
    }
    if (gains.empty()) gains = {0.0, 0.5, 1.0, 2.0, 4.0};
    pf::PathFollowEnv env(policy.settings().vehicle, pf::EnvParams{}, pf::PathGenParams{});
    pf::EvalParams params;
    params.tracks = tracks;
    params.first_seed = pf::kValidationSeedBase + 1000;
    std::printf("%6s %16s %10s %10s %10s\n", "K", "reward/step", "avg cte", "avg |dv|", "completed");
    for (double k : gains) {
      SpeedCorrected c(policy, k);
      const pf::EvalResult r = pf::EvaluateOnSeeds(c, env, params, false);
      std::printf("%6.2f %16.4f %10.4f %10.3f %7d/%d\n", k, r.average.avg_reward, r.average.avg_cte,
                  r.average.avg_abs_dv, pf::CompletedTracks(r), tracks);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
