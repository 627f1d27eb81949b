// The path-following environment (docs/environment.md): one episode drives
// one path. The car starts on the first waypoint; each step takes a normalised
// action (steering, acceleration) in [-1, 1]^2 and returns the 77-number
// observation, the paper's reward, and whether the episode terminated (a
// failure: the critic's target does not bootstrap) or was truncated (path
// completed or time limit: the target bootstraps).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "common/error.h"
#include "common/range_check.h"
#include "control/observation.h"
#include "env/episode_path.h"
#include "sense/sensors.h"
#include "sim/actuators.h"
#include "sim/dynamic_bicycle.h"
#include "sim/perturb.h"
#include "sim/vehicle.h"
#include "track/path.h"

namespace pf {

struct RewardParams {
  double cte_max = 0.2;        // [m] above this the reward is -1
  double base = 1.5;           // reward before penalties
  double w_cte = 0.8;          // per metre of cte
  double w_steer = 0.1;        // per |delta| / max_steer
  double w_speed = 0.8;        // per |v - v_ref| / v_ref
  double w_accel = 0.2;        // per |a[1]| (requested, clipped, normalised)
  double speed_err_max = 0.25; // |v - v_ref| / v_ref above this costs an extra...
  double speed_err_penalty = 1.0;  // ...this much

  // Each field's range ("reward.<key>").
  static const RangeTable<RewardParams>& Ranges();
  // "" if every field is in its range, else "reward.<key> = <value>: <why>".
  std::string Validate() const;
};

struct EnvParams {
  double cte_terminate = 2.0;     // [m] cte >= this terminates the episode
  double time_limit_factor = 1.5; // truncate after ceil(factor * T_ref / dt) steps
  // Past actions appended to the agent's observation (0: the paper's 77
  // numbers). A delayed or lagging car is not Markov in the 77 numbers: the
  // commands still on their way to the wheels matter.
  int action_history = 0;         // at most kMaxActionHistory
  // Look-ahead waypoints beyond the path's last one (docs/environment.md):
  // "repeat" (the last waypoint, the paper's layout) or "extend" (a straight
  // continuation of the last segment at the path's mean spacing, so that the
  // observation near the end looks like a road going on).
  std::string lookahead_past_end = "repeat";
  RewardParams reward;

  bool extend_lookahead() const { return lookahead_past_end == "extend"; }

  // Each field's range ("env.<key>"; the reward's: RewardParams::Ranges).
  static const RangeTable<EnvParams>& Ranges();
  // "" if every field (the reward's too) is in its range, else
  // "env.<key> = <value>: <why>".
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
  // `vehicle` is the nominal model (also the action scale and the path
  // generator's model); the simulated car is that model changed by `perturb`.
  PathFollowEnv(const VehicleParams& vehicle, const EnvParams& env, const PathGenParams& gen,
                const PerturbParams& perturb = PerturbParams{});

  // Changes the perturbation from the next Reset on (e.g. domain
  // randomisation per training episode). Throws pf::Error if invalid.
  void SetPerturb(const PerturbParams& perturb);

  // Starts an episode on the path generated from `seed`.
  void Reset(std::uint64_t seed);
  // Starts an episode on a given path (validated; throws pf::Error if unusable).
  // `noise_seed` seeds the sensor noise: Reset(GeneratePath(seed, ...), seed)
  // is exactly Reset(seed), e.g. with the generated path taken from a cache.
  void Reset(const Path& path, std::uint64_t noise_seed = 0);

  // Advances one step. Throws pf::Error on a NaN or infinite action, or when
  // the episode has already ended.
  StepResult Step(const Action& action);

  // Built from the estimated state (docs/environment.md has the layout).
  const Observation& observation() const { return obs_; }
  // The true state of the simulated car (metrics, logs; never a controller's input).
  const VehicleState& state() const { return state_; }
  // Lateral velocity and yaw rate of the dynamic model (zeros for the kinematic one).
  const DynamicState& dynamic_state() const { return dynamic_state_; }
  // What the sensors report.
  const VehicleState& estimated_state() const { return estimated_; }
  // The episode's whole path (a generated one is finished first if needed).
  const Path& path() const { return path_.Complete(); }
  // Projection of the true rear axle (cte, reward, progress).
  const Projection& projection() const { return tracker_.projection(); }
  // Projection of the estimated rear axle.
  const Projection& estimated_projection() const {
    return sensors_.noisy() ? est_tracker_.projection() : tracker_.projection();
  }
  // What a controller acts on. Throws pf::Error before the first Reset:
  // there is no path yet, and every controller would act on nothing.
  ControlInput control_input() const {
    if (!started_) throw Error("env: no episode has started (no path to act on); call reset first");
    return ControlInput{estimated_, path(), estimated_projection(), vehicle_, time(), obs_};
  }
  // The last env.action_history actions, newest first (2 numbers each).
  const ActionHistory& action_history() const { return history_; }
  int action_history_size() const { return 2 * params_.action_history; }
  // The action that reached the actuators in the last step (the one given
  // action_delay earlier).
  const Action& applied_action() const { return applied_action_; }
  const PerturbParams& perturb() const { return perturb_; }
  // The simulated car's parameters (nominal ones changed by the perturbation).
  const VehicleParams& true_vehicle_params() const { return true_vehicle_; }
  const StepInfo& info() const { return info_; }
  const VehicleParams& vehicle_params() const { return vehicle_; }
  const EnvParams& env_params() const { return params_; }
  const PathGenParams& path_params() const { return gen_; }
  int steps() const { return steps_; }
  int time_limit_steps() const { return path_.time_limit_steps(); }
  double time() const { return steps_ * vehicle_.dt; }
  bool done() const { return done_; }
  // The last clipped normalised action.
  const Action& last_action() const { return last_action_; }

  // The reward (docs/environment.md) for a post-step state; exposed for tests.
  static double Reward(const RewardParams& r, double cte, double delta, double max_steer, double v,
                       double v_ref, double a1);

 private:
  void StartEpisode(std::uint64_t noise_seed);
  void AdvancePlant(const Action& applied);
  void Measure();
  void ComputeObservation();

  VehicleParams vehicle_;       // nominal
  VehicleParams true_vehicle_;  // what the plant integrates
  bool dynamic_ = false;        // true_vehicle_.model == "dynamic"
  DynamicState dynamic_state_;
  EnvParams params_;
  PathGenParams gen_;
  PerturbParams perturb_;
  DeadTime dead_time_;
  ActuatorDynamics actuators_;
  Sensors sensors_;
  // Produced as the episode needs it; finishing it on request changes
  // nothing the episode computes, hence mutable.
  mutable EpisodePath path_;
  PathTracker tracker_;
  PathTracker est_tracker_;
  VehicleState state_;
  VehicleState estimated_;
  Observation obs_{};
  StepInfo info_;
  Action last_action_{};
  Action applied_action_{};
  ActionHistory history_{};
  int steps_ = 0;
  bool done_ = true;
  bool started_ = false;  // an episode has started (there is a path)
};

}  // namespace pf
