// Can any command sequence drive the start of a track under a given car?
//
//   drivable [--config FILE] [--set KEY=VALUE]... [--depth D] SEED...
//
// A controller that leaves the road may be a poor controller or a car that
// cannot do better. For each track seed this searches every sequence of
// the first D commands (default 9) from a grid (steering -1, -0.5, 0, 0.5,
// 1 of full lock at each step; the acceleration full braking or none
// throughout), the last held afterwards, on the true car of the config (its dead time, lags, limits;
// sensor noise plays no part: the commands are open loop). It prints the
// farthest any sequence got (% of the path, steps) and whether one
// completed the path. With a dead time of k steps the first k commands the
// car executes are the idle ones already in the pipeline, so the first D
// commands searched act during steps k .. k + D - 1.
//
// Why a grid suffices near the start (docs/controllers.md, "The autoware
// tracks nobody can drive"): in the kinematic car the heading changes per
// metre by tan(delta) / L whatever the speed, the steering angle after the
// rate limit and the lag is largest at every instant under full lock held
// from the first step, and full braking gives it the most time per metre;
// so full lock towards the curve with full braking turns the car the most
// per metre of any command, and the grid contains it.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "common/error.h"
#include "config/config.h"
#include "env/env.h"

namespace {

struct Best {
  double progress = 0.0;
  int steps = 0;
  bool completed = false;
  std::vector<pf::Action> commands;
};

const double kSteer[] = {-1.0, -0.5, 0.0, 0.5, 1.0};

// Drives `env` on with `held` until the episode ends or `max_steps`.
void Hold(pf::PathFollowEnv env, const pf::Action& held, int max_steps, std::vector<pf::Action>* prefix,
          Best* best) {
  double progress = 0.0;
  pf::EndReason end = pf::EndReason::kNone;
  while (!env.done() && env.steps() < max_steps) {
    const pf::StepResult r = env.Step(held);
    progress = r.info.progress;
    end = r.info.end_reason;
  }
  if (progress > best->progress) {
    best->progress = progress;
    best->steps = env.steps();
    best->completed = end == pf::EndReason::kPathCompleted;
    best->commands = *prefix;
  }
}

void Search(const pf::PathFollowEnv& env, double accel, int depth, int max_steps, std::vector<pf::Action>* prefix,
            Best* best, long long* leaves) {
  for (double s : kSteer) {
      const pf::Action u{s, accel};
      pf::PathFollowEnv next = env;
      const pf::StepResult r = next.Step(u);
      prefix->push_back(u);
      if (depth == 1 || next.done()) {
        ++*leaves;
        if (next.done()) {
          if (r.info.progress > best->progress) {
            best->progress = r.info.progress;
            best->steps = next.steps();
            best->completed = r.info.end_reason == pf::EndReason::kPathCompleted;
            best->commands = *prefix;
          }
        } else {
          Hold(next, u, max_steps, prefix, best);
        }
      } else {
        Search(next, accel, depth - 1, max_steps, prefix, best, leaves);
      }
      prefix->pop_back();
    }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    pf::Config cfg;
    int depth = 9;
    std::vector<std::uint64_t> seeds;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--config" && i + 1 < argc) {
        pf::LoadConfigFile(argv[++i], &cfg);
      } else if (a == "--set" && i + 1 < argc) {
        pf::ApplyOverride(argv[++i], &cfg);
      } else if (a == "--depth" && i + 1 < argc) {
        depth = std::atoi(argv[++i]);
        if (depth < 1 || depth > 12) throw pf::Error("--depth must be in 1..12");
      } else {
        char* end = nullptr;
        const unsigned long long seed = std::strtoull(a.c_str(), &end, 10);
        if (end == a.c_str() || *end != '\0') throw pf::Error("not a track seed: " + a);
        seeds.push_back(seed);
      }
    }
    if (seeds.empty()) throw pf::Error("usage: drivable [--config FILE] [--set KEY=VALUE]... [--depth D] SEED...");
    if (const std::string err = cfg.Validate(); !err.empty()) throw pf::Error(err);
    std::printf("| seed | sequences | farthest [%% of path] | steps | completed | its commands (steer, accel) |\n");
    std::printf("|---:|---:|---:|---:|:---|:---|\n");
    for (std::uint64_t seed : seeds) {
      pf::PathFollowEnv env = pf::MakeEnv(cfg);
      env.Reset(seed);
      Best best;
      std::vector<pf::Action> prefix;
      long long leaves = 0;
      for (double accel : {-1.0, 0.0}) Search(env, accel, depth, env.time_limit_steps(), &prefix, &best, &leaves);
      std::string commands;
      for (const pf::Action& u : best.commands) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%s(%g, %g)", commands.empty() ? "" : " ", u[0], u[1]);
        commands += buf;
      }
      std::printf("| %llu | %lld | %.1f | %d | %s | %s |\n", static_cast<unsigned long long>(seed), leaves,
                  100.0 * best.progress, best.steps, best.completed ? "yes" : "no", commands.c_str());
      std::fflush(stdout);
    }
    return 0;
  } catch (const pf::Error& e) {
    std::fprintf(stderr, "drivable: %s\n", e.what());
    return 1;
  }
}
