// The path-following environment (SPEC section 3): one episode drives one
// path. The car starts on the first waypoint; each step takes a normalised
// action (steering, acceleration) in [-1, 1]^2 and returns the 77-number
// observation, the paper's reward, and whether the episode terminated (a
// failure: the critic's target does not bootstrap) or was truncated (path
// completed or time limit: the target bootstraps).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "sim/vehicle.h"
#include "track/path.h"

namespace pf {

constexpr int kLookaheadWaypoints = 25;
constexpr int kObsSize = 3 * kLookaheadWaypoints + 2;  // 77
constexpr int kActionSize = 2;

using Observation = std::array<double, kObsSize>;
using Action = std::array<double, kActionSize>;

struct RewardParams {
  double cte_max = 0.2;        // [m] above this the reward is -1
  double base = 1.5;           // reward before penalties
  double w_cte = 0.8;          // per metre of cte
  double w_steer = 0.1;        // per |delta| / max_steer
  double w_speed = 0.8;        // per |v - v_ref| / v_ref
  double w_accel = 0.2;        // per |a[1]| (requested, clipped, normalised)
  double speed_err_max = 0.25; // |v - v_ref| / v_ref above this costs an extra...
  double speed_err_penalty = 1.0;  // ...this much

  std::string Validate() const;
};

struct EnvParams {
  double cte_terminate = 2.0;     // [m] cte >= this terminates the episode
  double time_limit_factor = 1.5; // truncate after ceil(factor * T_ref / dt) steps
  RewardParams reward;

  std::string Validate() const;
};

enum class EndReason { kNone, kCteExceeded, kStopped, kPathCompleted, kTimeLimit };
const char* EndReasonName(EndReason r);

struct StepInfo {
  double cte = 0.0;       // [m]
  double v_ref = 0.0;     // [m/s] at the projection
  double s = 0.0;         // [m] arc length of the projection
  double progress = 0.0;  // s / path length, in [0, 1]
  EndReason end_reason = EndReason::kNone;
};

struct StepResult {
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
  StepInfo info;
  bool done() const { return terminated || truncated; }
};

class PathFollowEnv {
 public:
  PathFollowEnv(const VehicleParams& vehicle, const EnvParams& env, const PathGenParams& gen);

  // Starts an episode on the path generated from `seed`.
  void Reset(std::uint64_t seed);
  // Starts an episode on a given path (validated; throws pf::Error if unusable).
  void Reset(const Path& path);

  // Advances one step. Throws pf::Error on a NaN or infinite action, or when
  // the episode has already ended.
  StepResult Step(const Action& action);

  const Observation& observation() const { return obs_; }
  const VehicleState& state() const { return state_; }
  const Path& path() const { return path_; }
  const Projection& projection() const { return tracker_.projection(); }
  const StepInfo& info() const { return info_; }
  const VehicleParams& vehicle_params() const { return vehicle_; }
  const EnvParams& env_params() const { return params_; }
  const PathGenParams& path_params() const { return gen_; }
  int steps() const { return steps_; }
  int time_limit_steps() const { return time_limit_; }
  double time() const { return steps_ * vehicle_.dt; }
  bool done() const { return done_; }
  // The last clipped normalised action.
  const Action& last_action() const { return last_action_; }

  // The reward of SPEC section 3 for a post-step state; exposed for tests.
  static double Reward(const RewardParams& r, double cte, double delta, double max_steer, double v,
                       double v_ref, double a1);

 private:
  void StartEpisode();
  void ComputeObservation();

  VehicleParams vehicle_;
  EnvParams params_;
  PathGenParams gen_;
  Path path_;
  PathTracker tracker_;
  VehicleState state_;
  Observation obs_{};
  StepInfo info_;
  Action last_action_{};
  int steps_ = 0;
  int time_limit_ = 0;
  bool done_ = true;
};

}  // namespace pf
