#include "config/config.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>
#include <stdexcept>
#include <type_traits>

#include "common/error.h"
#include "common/one_line.h"
#include "common/suggest.h"
#include "config/controller_factory.h"
#include "config/toml_file.h"
#include "common/io.h"

namespace pf {

namespace {

using Ref = ConfigField::Ref;

template <typename Member>
ConfigField F(const char* section, const char* key, const char* help, Member member) {
  return ConfigField{section, key, help, [member](Config& c) -> Ref { return member(c); }, Range()};
}

#define PF_FIELD(section, key, expr, help) F(section, key, help, [](Config& c) { return &(c.expr); })

// The keys of the shared speed controller (control/speed_control.h), the
// same in every controller section that uses it.
template <typename GetSpeed>
void AddSpeedFields(std::vector<ConfigField>* f, const char* section, GetSpeed speed) {
  f->push_back(F(section, "speed_kp", "[1/s] speed P gain", [speed](Config& c) { return &speed(c).kp; }));
  f->push_back(F(section, "speed_preview_time", "[s] v_ref read this far ahead",
                 [speed](Config& c) { return &speed(c).preview_time; }));
  f->push_back(F(section, "speed_feedforward", "weight of the reference acceleration feed-forward",
                 [speed](Config& c) { return &speed(c).feedforward; }));
}

// Where a setting's value lives in a Config.
const void* Address(const Ref& ref) {
  return std::visit([](auto* value) -> const void* { return value; }, ref);
}

// Gives the settings in `table` (fields of the struct `sub` returns) their
// ranges. Each entry must name the setting of its member (after `prefix`),
// so that the struct's own messages and the config's agree.
template <typename S, typename Sub>
void AttachRanges(std::vector<ConfigField>* fields, Sub sub, const RangeTable<S>& table,
                  const std::string& prefix = "") {
  Config sample;
  for (const FieldRange<S>& entry : table) {
    const void* at = std::visit([&](auto member) -> const void* { return &(sub(sample).*member); }, entry.member);
    auto it = std::find_if(fields->begin(), fields->end(),
                           [&](const ConfigField& f) { return Address(f.ref(sample)) == at; });
    if (it == fields->end() || it->name() != prefix + entry.name)
      throw std::logic_error("config: the range of " + prefix + entry.name + " is not that setting's");
    it->range = entry.range;
  }
}

std::vector<ConfigField> MakeFields() {
  std::vector<ConfigField> f = {
      PF_FIELD("vehicle", "dt", vehicle.dt, "[s] control and integration step"),
      PF_FIELD("vehicle", "wheelbase", vehicle.wheelbase, "[m] rear axle to front axle"),
      PF_FIELD("vehicle", "max_steer_deg", vehicle.max_steer_deg, "[deg] steering limit, also the action scale"),
      PF_FIELD("vehicle", "max_steer_rate_deg", vehicle.max_steer_rate_deg, "[deg/s] steering-rate limit"),
      PF_FIELD("vehicle", "max_accel", vehicle.max_accel, "[m/s^2] acceleration limit, also the action scale"),
      PF_FIELD("vehicle", "model", vehicle.model,
               "simulated car: \"kinematic\" (the paper's) or \"dynamic\" (tire forces; docs/vehicle_dynamics.md)"),
      PF_FIELD("vehicle", "mass", vehicle.dynamic.mass, "[kg] dynamic model"),
      PF_FIELD("vehicle", "yaw_inertia", vehicle.dynamic.yaw_inertia, "[kg m^2] dynamic model"),
      PF_FIELD("vehicle", "cg_to_front", vehicle.dynamic.cg_to_front, "[m] CG to front axle, dynamic model"),
      PF_FIELD("vehicle", "cornering_stiffness_front", vehicle.dynamic.cornering_stiffness_front,
               "[N/rad] front axle, dynamic model"),
      PF_FIELD("vehicle", "cornering_stiffness_rear", vehicle.dynamic.cornering_stiffness_rear,
               "[N/rad] rear axle, dynamic model"),
      PF_FIELD("vehicle", "blend_speed_low", vehicle.dynamic.blend_speed_low,
               "[m/s] below: the kinematic model (the dynamic one is singular at standstill)"),
      PF_FIELD("vehicle", "blend_speed_high", vehicle.dynamic.blend_speed_high,
               "[m/s] above: the dynamic model; blended in between"),

      PF_FIELD("path", "length", path.length, "[m] driven length of a generated path"),
      PF_FIELD("path", "waypoint_spacing", path.waypoint_spacing, "[m] arc-length spacing of waypoints"),
      PF_FIELD("path", "v_avg_min", path.v_avg_min, "[m/s] v_avg ~ U(v_avg_min, v_avg_max) per path"),
      PF_FIELD("path", "v_avg_max", path.v_avg_max, "[m/s]"),
      PF_FIELD("path", "steer_req_max_deg", path.steer_req_max_deg, "[deg] delta_req ~ U(-this, this) per step"),
      PF_FIELD("path", "accel_req_max", path.accel_req_max,
               "[m/s^2] a_req ~ U(-this, this) above v_avg, U(0, this) below"),
      PF_FIELD("path", "max_lateral_accel", path.max_lateral_accel,
               "[m/s^2] v_ref capped by sqrt(this / curvature), reachable with max_accel (0: off)"),

      PF_FIELD("env", "cte_terminate", env.cte_terminate, "[m] cte >= this terminates the episode"),
      PF_FIELD("env", "time_limit_factor", env.time_limit_factor,
               "truncate after ceil(this * T_ref / dt) steps"),
      PF_FIELD("env", "action_history", env.action_history,
               "past actions appended to the agent's observation (0: the paper's 77 numbers)"),
      PF_FIELD("env", "lookahead_past_end", env.lookahead_past_end,
               "look-ahead waypoints past the path's end: \"repeat\" the last (the paper's) or \"extend\" it straight"),

      PF_FIELD("perturb", "action_delay", perturb.action_delay,
               "[s] dead time between a command and the actuators, a multiple of vehicle.dt"),
      PF_FIELD("perturb", "steer_lag", perturb.steer_lag,
               "[s] first-order lag of the steering angle behind the rate-limited command"),
      PF_FIELD("perturb", "accel_lag", perturb.accel_lag, "[s] first-order lag of the acceleration"),
      PF_FIELD("perturb", "steer_bias_deg", perturb.steer_bias_deg,
               "[deg] road-wheel angle minus the reported steering angle"),
      PF_FIELD("perturb", "pose_noise", perturb.pose_noise, "[m] sigma of the estimated x and y"),
      PF_FIELD("perturb", "heading_noise", perturb.heading_noise, "[rad] sigma of the estimated heading"),
      PF_FIELD("perturb", "speed_noise", perturb.speed_noise, "[m/s] sigma of the estimated speed"),
      PF_FIELD("perturb", "wheelbase_scale", perturb.wheelbase_scale, "true wheelbase / the nominal one"),
      PF_FIELD("perturb", "mass_scale", perturb.mass_scale,
               "true mass and yaw inertia / the nominal ones (dynamic model)"),
      PF_FIELD("perturb", "friction", perturb.friction, "road friction coefficient mu (dynamic model)"),
      PF_FIELD("perturb", "seed", perturb.seed, "noise seed, mixed with each track's seed"),

      PF_FIELD("reward", "cte_max", env.reward.cte_max, "[m] above this cte the reward is -1"),
      PF_FIELD("reward", "base", env.reward.base, "reward before penalties"),
      PF_FIELD("reward", "w_cte", env.reward.w_cte, "penalty per metre of cte"),
      PF_FIELD("reward", "w_steer", env.reward.w_steer, "penalty per |delta| / max_steer"),
      PF_FIELD("reward", "w_speed", env.reward.w_speed, "penalty per |v - v_ref| / v_ref"),
      PF_FIELD("reward", "w_accel", env.reward.w_accel, "penalty per |a[1]|"),
      PF_FIELD("reward", "speed_err_max", env.reward.speed_err_max,
               "|v - v_ref| / v_ref above this costs speed_err_penalty"),
      PF_FIELD("reward", "speed_err_penalty", env.reward.speed_err_penalty, "extra penalty for a large speed error"),

      PF_FIELD("eval", "tracks", eval.tracks, "number of test tracks"),
      PF_FIELD("eval", "first_seed", eval.first_seed, "seed of the first test track (>= 1e12: never used in training)"),

      PF_FIELD("train", "seed", train.seed, "run seed: networks, episode paths, noise (< 1e6)"),
      PF_FIELD("train", "epochs", train.epochs, "epochs (paper: 10)"),
      PF_FIELD("train", "episodes_per_epoch", train.episodes_per_epoch, "episodes per epoch (paper: 500)"),
      PF_FIELD("train", "checkpoint_every", train.checkpoint_every, "episodes between checkpoints (0: end only)"),
      PF_FIELD("train", "initial_explore_episodes", train.initial_explore_episodes,
               "first episodes with uniform random actions (paper: ~1000)"),
      PF_FIELD("train", "noise_sigma_scale", train.noise_sigma_scale, "sigma ~ |N(0, this^2)| per episode"),
      PF_FIELD("train", "noise_amp_scale", train.noise_amp_scale, "A ~ |N(0, this^2)| per episode"),
      PF_FIELD("train", "noise_omega_scale", train.noise_omega_scale, "[rad/s] omega ~ |N(0, this^2)| per episode"),
      PF_FIELD("train", "noise_decay", train.noise_decay, "noise amplitude multiplier decay per episode"),
      PF_FIELD("train", "exploration", train.exploration,
               "noise of ddpg / td3: \"sinusoidal\" (the paper's) or \"gaussian\" (N(0, gaussian_sigma^2) per step)"),
      PF_FIELD("train", "gaussian_sigma", train.gaussian_sigma, "sigma of the \"gaussian\" exploration noise"),
      PF_FIELD("train", "validate_every", train.validate_every,
               "episodes between validations of the noise-free policy after the uniform phase (0: none)"),
      PF_FIELD("train", "validation_tracks", train.validation_tracks,
               "validation tracks (seeds 2e12 + i: neither training nor test tracks)"),
      PF_FIELD("train", "select_policy", train.select_policy,
               "policy.safetensors holds the \"best\" validated or the \"last\" weights"),
      PF_FIELD("train", "select_metric", train.select_metric,
               "validation score after tracks completed: \"reward\" per step or \"table1\" (relative to the paper)"),
      PF_FIELD("train", "keep_validated_policies", train.keep_validated_policies,
               "also keep every validated policy in policies/episode_NNNNNN.safetensors"),
      PF_FIELD("train", "tensorboard", train.tensorboard,
               "also write TensorBoard event files of the run's progress into RUN/tensorboard (docs/training.md)"),

      PF_FIELD("train.randomize", "probability", train.randomize.probability,
               "share of training episodes in a drawn world (0: off; docs/robustness.md)"),
      PF_FIELD("train.randomize", "joint", train.randomize.joint,
               "one severity per episode drives every perturbation together (false: independent draws)"),
      PF_FIELD("train.randomize", "action_delay_max", train.randomize.action_delay_max,
               "[s] dead time ~ dt * U{0, ..., this / dt}"),
      PF_FIELD("train.randomize", "steer_lag_max", train.randomize.steer_lag_max, "[s] steering lag ~ U(0, this)"),
      PF_FIELD("train.randomize", "accel_lag_max", train.randomize.accel_lag_max, "[s] acceleration lag ~ U(0, this)"),
      PF_FIELD("train.randomize", "steer_bias_deg_max", train.randomize.steer_bias_deg_max,
               "[deg] steering misalignment ~ U(-this, this)"),
      PF_FIELD("train.randomize", "pose_noise_max", train.randomize.pose_noise_max, "[m] pose noise sigma ~ U(0, this)"),
      PF_FIELD("train.randomize", "heading_noise_max", train.randomize.heading_noise_max,
               "[rad] heading noise sigma ~ U(0, this)"),
      PF_FIELD("train.randomize", "speed_noise_max", train.randomize.speed_noise_max,
               "[m/s] speed noise sigma ~ U(0, this)"),
      PF_FIELD("train.randomize", "wheelbase_scale_min", train.randomize.wheelbase_scale_min,
               "true / nominal wheelbase ~ U(min, max)"),
      PF_FIELD("train.randomize", "wheelbase_scale_max", train.randomize.wheelbase_scale_max, "the upper end"),
      PF_FIELD("train.randomize", "mass_scale_min", train.randomize.mass_scale_min,
               "true / nominal mass ~ U(min, max) (dynamic model)"),
      PF_FIELD("train.randomize", "mass_scale_max", train.randomize.mass_scale_max, "the upper end"),
      PF_FIELD("train.randomize", "friction_min", train.randomize.friction_min, "road mu ~ U(min, max) (dynamic model)"),
      PF_FIELD("train.randomize", "friction_max", train.randomize.friction_max, "the upper end"),
      PF_FIELD("train.randomize", "validate", train.randomize.validate,
               "the selecting validation drives drawn worlds too (fixed per validation track)"),

      PF_FIELD("agent", "algorithm", train.learner.algorithm,
               "learning algorithm: \"ddpg\" (the paper's), \"td3\" or \"sac\" (docs/algorithms.md)"),
      PF_FIELD("agent", "residual_base", train.residual.base,
               "residual learning: the policy corrects this controller's action (\"none\": it drives alone; "
               "\"stanley\", \"pure_pursuit\", \"mpc\": with that section's settings; docs/training.md)"),
      PF_FIELD("agent", "residual_steer", train.residual.steer,
               "largest correction of the normalised steering command by a residual policy"),
      PF_FIELD("agent", "residual_accel", train.residual.accel,
               "largest correction of the normalised acceleration command by a residual policy"),
      PF_FIELD("agent", "residual_told_true", train.residual.told_true,
               "share of training episodes whose residual base is told the true car's dead time and lags "
               "instead of [policy]'s nominal ones"),
      PF_FIELD("learner", "replay_capacity", train.replay_capacity, "replay buffer size (paper: 100000)"),
      PF_FIELD("learner", "batch_size", train.learner.batch_size, "minibatch size"),
      PF_FIELD("learner", "learning_starts", train.learning_starts, "transitions stored before updates start"),
      PF_FIELD("learner", "update_every", train.update_every, "environment steps between rounds of updates"),
      PF_FIELD("learner", "updates_per_step", train.updates_per_step, "gradient steps per round of updates"),
      PF_FIELD("learner", "gamma", train.learner.gamma, "discount factor"),
      PF_FIELD("learner", "tau", train.learner.tau, "Polyak rate rho of the target networks"),
      PF_FIELD("learner", "actor_lr", train.learner.actor_lr, "actor Adam learning rate in epoch 0"),
      PF_FIELD("learner", "critic_lr", train.learner.critic_lr, "critic Adam learning rate in epoch 0"),
      PF_FIELD("learner", "critic_weight_decay", train.learner.critic_weight_decay,
               "L2 weight decay of the critic's Adam (original DDPG: 0.01)"),
      PF_FIELD("learner", "lr_decay", train.lr_decay, "both learning rates x this at each new epoch"),
      PF_FIELD("learner", "lr_decay_start_epoch", train.lr_decay_start_epoch,
               "the per-epoch schedule starts here: epochs 0..this at the initial rates, then x lr_decay per epoch"),
      PF_FIELD("learner", "hidden", train.learner.hidden, "width of every hidden layer (paper: 128)"),
      PF_FIELD("learner", "batch_norm", train.learner.batch_norm, "BatchNorm in the actor (paper: true)"),
      PF_FIELD("learner", "end_bootstrap", train.end_bootstrap,
               "critic target on the step reaching the path's end bootstraps from the \"next\" or \"last\" observation"),
      PF_FIELD("learner", "obs_scale_position", train.obs_scale_position, "waypoint x', y' [m] scaled by this"),
      PF_FIELD("learner", "obs_scale_speed", train.obs_scale_speed, "v - v_ref_i [m/s] scaled by this"),
      PF_FIELD("learner", "obs_scale_v", train.obs_scale_v, "v [m/s] scaled by this"),

      PF_FIELD("td3", "policy_noise", train.learner.td3.policy_noise, "sigma of the target policy smoothing noise"),
      PF_FIELD("td3", "noise_clip", train.learner.td3.noise_clip, "smoothing noise clipped to [-this, this]"),
      PF_FIELD("td3", "policy_delay", train.learner.td3.policy_delay, "critic steps per actor and target step"),

      PF_FIELD("sac", "alpha_init", train.learner.sac.alpha_init, "entropy temperature at the start"),
      PF_FIELD("sac", "autotune", train.learner.sac.autotune, "learn the temperature towards target_entropy"),
      PF_FIELD("sac", "target_entropy", train.learner.sac.target_entropy, "target entropy (-action_dim)"),
      PF_FIELD("sac", "log_std_min", train.learner.sac.log_std_min, "the actor's log sigma is squashed into [min, max]"),
      PF_FIELD("sac", "log_std_max", train.learner.sac.log_std_max, "the upper end"),

      PF_FIELD("pure_pursuit", "k", pure_pursuit.k, "[s] look-ahead per m/s of speed"),
      PF_FIELD("pure_pursuit", "lfc", pure_pursuit.lfc, "[m] constant look-ahead"),
  };
  AddSpeedFields(&f, "pure_pursuit", [](Config& c) -> SpeedControlParams& { return c.pure_pursuit.speed; });
  f.insert(f.end(), {
      PF_FIELD("stanley", "k", stanley.k, "[1/s] cross-track gain"),
      PF_FIELD("stanley", "k_soft", stanley.k_soft, "[m/s] softening speed of atan(k e / (k_soft + v))"),
      PF_FIELD("stanley", "k_heading", stanley.k_heading, "heading-error gain about the steady state (1: textbook)"),
      PF_FIELD("stanley", "offset_compensation", stanley.offset_compensation,
               "weight of the steady-state front-axle offset (0: textbook)"),
      PF_FIELD("stanley", "k_ff", stanley.k_ff, "weight of the previewed curvature feed-forward (0: textbook)"),
      PF_FIELD("stanley", "preview_time", stanley.preview_time, "[s] preview of the curvature feed-forward"),
      PF_FIELD("stanley", "curvature_window", stanley.curvature_window, "[m] half window of the curvature estimate"),
      PF_FIELD("stanley", "discrete_heading", stanley.discrete_heading,
               "weight of the discrete-time heading correction (0: textbook)"),
      PF_FIELD("stanley", "delay_compensation", stanley.delay_compensation,
               "[s] nominal dead time predicted through with the nominal model (0: off)"),
  });
  AddSpeedFields(&f, "stanley", [](Config& c) -> SpeedControlParams& { return c.stanley.speed; });
  f.insert(f.end(), {
      PF_FIELD("mpc", "horizon", mpc.horizon, "[steps] prediction horizon"),
      PF_FIELD("mpc", "max_iterations", mpc.max_iterations, "iLQR iterations per control step (warm start)"),
      PF_FIELD("mpc", "cold_iterations", mpc.cold_iterations, "iLQR iterations of an episode's first step"),
      PF_FIELD("mpc", "tolerance", mpc.tolerance, "stop when the relative cost decrease is below this"),
      PF_FIELD("mpc", "w_cte", mpc.w_cte, "[1/m^2] weight of the squared cross-track error"),
      PF_FIELD("mpc", "w_speed", mpc.w_speed, "[s^2/m^2] weight of the squared speed error"),
      PF_FIELD("mpc", "w_heading", mpc.w_heading, "[1/rad^2] weight of the squared heading error"),
      PF_FIELD("mpc", "w_steer_rate", mpc.w_steer_rate, "weight of (steering rate / max rate)^2"),
      PF_FIELD("mpc", "w_accel", mpc.w_accel, "weight of (a / max_accel)^2"),
      PF_FIELD("mpc", "terminal_weight", mpc.terminal_weight, "multiplies the state cost of the last step"),
      PF_FIELD("mpc", "delay_compensation", mpc.delay_compensation,
               "[s] nominal dead time: plan from the state predicted through the commands sent (0: off)"),
      PF_FIELD("mpc", "plan_past_end", mpc.plan_past_end,
               "[s] the plan ends this long after the car reaches the path's end (>= horizon x dt: never shrinks)"),
      PF_FIELD("mpc", "model", mpc.model,
               "prediction model: \"kinematic\" (the bicycle; behind lags if steer_lag or accel_lag > 0) or "
               "\"dynamic\" (the tire model of vehicle.model = \"dynamic\", nominal parameters)"),
      PF_FIELD("mpc", "steer_lag", mpc.steer_lag,
               "[s] nominal first-order lag of the steering angle behind its command, a state of the prediction "
               "(0: not modelled)"),
      PF_FIELD("mpc", "accel_lag", mpc.accel_lag,
               "[s] nominal first-order lag of the acceleration behind its command (0: not modelled)"),
      PF_FIELD("mpc", "friction", mpc.friction, "nominal road friction coefficient of the dynamic model"),
      PF_FIELD("mpc", "estimate_gain", mpc.estimate_gain,
               "gain of the observer that pulls the model's prediction of the pose and speed towards the "
               "estimate (1: the estimate as it is)"),
      PF_FIELD("mpc", "longitudinal", mpc.longitudinal,
               "the acceleration command: the \"plan\"'s, or the \"speed\" controller's (mpc.speed_*; the MPC "
               "plans the steering)"),
  });
  AddSpeedFields(&f, "mpc", [](Config& c) -> SpeedControlParams& { return c.mpc.speed; });
  f.insert(f.end(), {
      PF_FIELD("mpc", "estimator", mpc.estimator,
               "the state planned from: \"measured\" (the estimate as given) or \"kalman\" (a Kalman filter on "
               "the prediction model, told the sensors' noise: mpc.kalman_*)"),
      PF_FIELD("mpc", "kalman_pose_sigma", mpc.kalman.pose_sigma, "[m] the sensors' nominal sigma of x and y"),
      PF_FIELD("mpc", "kalman_heading_sigma", mpc.kalman.heading_sigma, "[rad] the sensors' nominal heading sigma"),
      PF_FIELD("mpc", "kalman_speed_sigma", mpc.kalman.speed_sigma, "[m/s] the sensors' nominal speed sigma"),
      PF_FIELD("mpc", "kalman_pose_drift", mpc.kalman.pose_drift,
               "[m] process noise: sigma per step of the pose's departure from the model"),
      PF_FIELD("mpc", "kalman_heading_drift", mpc.kalman.heading_drift,
               "[rad] process noise: sigma per step of the heading's departure from the model"),
      PF_FIELD("mpc", "kalman_speed_drift", mpc.kalman.speed_drift,
               "[m/s] process noise: sigma per step of the speed's departure from the model"),
      PF_FIELD("mpc", "kalman_wheelbase_sigma", mpc.kalman.wheelbase_sigma,
               "[m] prior sigma of the wheelbase, estimated with the state (0: the nominal one, not estimated)"),
      PF_FIELD("mpc", "kalman_wheelbase_drift", mpc.kalman.wheelbase_drift,
               "[m] sigma per step of the estimated wheelbase's random walk"),
      PF_FIELD("mpc", "kalman_steer_bias_sigma", mpc.kalman.steer_bias_sigma,
               "[rad] prior sigma of the road wheels' misalignment, estimated with the state (0: none, not "
               "estimated)"),
      PF_FIELD("mpc", "kalman_steer_bias_drift", mpc.kalman.steer_bias_drift,
               "[rad] sigma per step of the estimated misalignment's random walk"),
  });
  f.insert(f.end(), {
      PF_FIELD("policy", "delay_compensation", policy.delay_compensation,
               "[s] nominal dead time: a learned policy acts on the state predicted through the commands sent "
               "(0: off); a residual policy's base is told it instead"),
      PF_FIELD("policy", "steer_lag", policy.steer_lag,
               "[s] nominal steering lag told to a residual policy's MPC base (0: none)"),
      PF_FIELD("policy", "accel_lag", policy.accel_lag,
               "[s] nominal acceleration lag told to a residual policy's MPC base (0: none)"),

      PF_FIELD("shield", "fallback", shield.fallback,
               "registered controller that takes over under --shield"),
      PF_FIELD("shield", "horizon", shield.horizon,
               "[s] prediction horizon on the nominal model (0: no prediction)"),
      PF_FIELD("shield", "hold_time", shield.hold_time,
               "[s] the prediction holds the proposed action this long, then predict_with drives"),
      PF_FIELD("shield", "predict_with", shield.predict_with,
               "registered controller that drives the prediction after the hold (on the nominal model)"),
      PF_FIELD("shield", "cte_envelope", shield.cte_envelope, "[m] a predicted |cte| above this hands over"),
      PF_FIELD("shield", "heading_envelope_deg", shield.heading_envelope_deg,
               "[deg] a predicted |heading error| above this hands over"),
      PF_FIELD("shield", "out_of_distribution", shield.out_of_distribution,
               "hand over on observations unlike the policy's training ones (needs obs_stats in the policy file)"),
      PF_FIELD("shield", "ood_margin", shield.ood_margin,
               "a feature may leave its training range by this share of the range"),
      PF_FIELD("shield", "ood_distance", shield.ood_distance,
               "distance-score limit, as a multiple of the largest training observation's score"),
      PF_FIELD("shield", "hot_standby", shield.hot_standby,
               "the fallback computes its action every step, so it takes over with a current plan "
               "(false: reset at each hand-over)"),
      PF_FIELD("shield", "release_steps", shield.release_steps,
               "consecutive clean steps before the primary drives again"),
      PF_FIELD("shield", "release_fraction", shield.release_fraction,
               "the envelopes a release must meet, as a share of the hand-over envelopes"),
      PF_FIELD("shield", "release_backoff", shield.release_backoff,
               "each hand-over of an episode multiplies the clean steps the next release needs by this "
               "(1: always release_steps)"),
  });
  // Each setting's range is its module's, from the table beside its params
  // struct (the struct checks the same ranges when built without a config).
  using C = Config;
  AttachRanges(&f, [](C& c) -> VehicleParams& { return c.vehicle; }, VehicleParams::Ranges());
  AttachRanges(&f, [](C& c) -> DynamicVehicleParams& { return c.vehicle.dynamic; }, DynamicVehicleParams::Ranges());
  AttachRanges(&f, [](C& c) -> PathGenParams& { return c.path; }, PathGenParams::Ranges());
  AttachRanges(&f, [](C& c) -> EnvParams& { return c.env; }, EnvParams::Ranges());
  AttachRanges(&f, [](C& c) -> RewardParams& { return c.env.reward; }, RewardParams::Ranges());
  AttachRanges(&f, [](C& c) -> PerturbParams& { return c.perturb; }, PerturbParams::Ranges());
  AttachRanges(&f, [](C& c) -> EvalParams& { return c.eval; }, EvalParams::Ranges());
  AttachRanges(&f, [](C& c) -> TrainParams& { return c.train; }, TrainParams::Ranges());
  AttachRanges(&f, [](C& c) -> RandomizeParams& { return c.train.randomize; }, RandomizeParams::Ranges());
  AttachRanges(&f, [](C& c) -> LearnerParams& { return c.train.learner; }, LearnerParams::Ranges());
  AttachRanges(&f, [](C& c) -> ResidualParams& { return c.train.residual; }, ResidualParams::Ranges());
  AttachRanges(&f, [](C& c) -> Td3Params& { return c.train.learner.td3; }, Td3Params::Ranges());
  AttachRanges(&f, [](C& c) -> SacParams& { return c.train.learner.sac; }, SacParams::Ranges());
  AttachRanges(&f, [](C& c) -> PurePursuitParams& { return c.pure_pursuit; }, PurePursuitParams::Ranges());
  AttachRanges(&f, [](C& c) -> SpeedControlParams& { return c.pure_pursuit.speed; }, SpeedControlParams::Ranges(),
               "pure_pursuit.");
  AttachRanges(&f, [](C& c) -> StanleyParams& { return c.stanley; }, StanleyParams::Ranges());
  AttachRanges(&f, [](C& c) -> SpeedControlParams& { return c.stanley.speed; }, SpeedControlParams::Ranges(),
               "stanley.");
  AttachRanges(&f, [](C& c) -> MpcParams& { return c.mpc; }, MpcParams::Ranges());
  AttachRanges(&f, [](C& c) -> SpeedControlParams& { return c.mpc.speed; }, SpeedControlParams::Ranges(), "mpc.");
  AttachRanges(&f, [](C& c) -> KalmanParams& { return c.mpc.kalman; }, KalmanParams::Ranges(), "mpc.");
  AttachRanges(&f, [](C& c) -> PolicyParams& { return c.policy; }, PolicyParams::Ranges());
  AttachRanges(&f, [](C& c) -> ShieldParams& { return c.shield; }, ShieldParams::Ranges());
  for (ConfigField& field : f)
    if (field.section == "shield" && (field.key == "fallback" || field.key == "predict_with"))
      field.range = ControllerNameRange();
  return f;
}

#undef PF_FIELD

// Sections renamed, read under their old names too: config files, run
// folders, the shipped models' config.toml and sweep files written before
// the rename still load to the identical config. Saved configs use the new
// name. [ddpg] held the settings every learner shares (TD3's and SAC's too).
struct SectionAlias {
  const char* old_name;
  const char* name;
};
const SectionAlias kSectionAliases[] = {{"ddpg", "learner"}};

// The section's current name (itself unless it is an old name).
std::string CanonicalSection(const std::string& section) {
  for (const SectionAlias& a : kSectionAliases)
    if (section == a.old_name) return a.name;
  return section;
}

// "section.key" with the section's current name.
std::string CanonicalSetting(const std::string& name) {
  const auto dot = name.rfind('.');
  return dot == std::string::npos ? name : CanonicalSection(name.substr(0, dot)) + name.substr(dot);
}

const ConfigField* FindField(const std::string& section_in, const std::string& key) {
  const std::string section = CanonicalSection(section_in);
  for (const ConfigField& f : ConfigFields())
    if (f.section == section && f.key == key) return &f;
  return nullptr;
}

bool KnownSection(const std::string& section_in) {
  const std::string section = CanonicalSection(section_in);
  for (const ConfigField& f : ConfigFields())
    if (f.section == section) return true;
  return false;
}

std::string SectionList() {
  std::set<std::string> seen;
  std::string out;
  for (const ConfigField& f : ConfigFields())
    if (seen.insert(f.section).second) out += (out.empty() ? "" : ", ") + f.section;
  return out;
}

// Every setting's "section.key", for suggestions; under a renamed section's
// old name too, so that "ddpg.gama" is answered with "ddpg.gamma".
std::vector<std::string> FieldNames() {
  std::vector<std::string> names;
  for (const ConfigField& f : ConfigFields()) names.push_back(f.name());
  for (const SectionAlias& a : kSectionAliases)
    for (const ConfigField& f : ConfigFields())
      if (f.section == a.name) names.push_back(std::string(a.old_name) + "." + f.key);
  return names;
}

// After "unknown section [X]": the nearest section, or the list of them.
std::string SectionHint(const std::string& section) {
  std::vector<std::string> sections;
  for (const ConfigField& f : ConfigFields())
    if (std::find(sections.begin(), sections.end(), f.section) == sections.end()) sections.push_back(f.section);
  const std::string near = DidYouMean(section, sections);
  return near.empty() ? " (known: " + SectionList() + ")" : near;
}

// Sets a field from text (overrides); throws with `where` as the prefix.
void SetFromText(const ConfigField& f, Config* cfg, const std::string& text, const std::string& where) {
  const Ref ref = f.ref(*cfg);
  auto fail = [&](const char* type) {
    throw Error(where + ": " + f.name() + " expects " + type + ", got '" + text + "'");
  };
  if (auto* d = std::get_if<double*>(&ref)) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v))
      fail("a finite number");
    **d = v;
  } else if (auto* i = std::get_if<int*>(&ref)) {
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || v < -2147483647L ||
        v > 2147483647L)
      fail("an integer");
    **i = static_cast<int>(v);
  } else if (auto* u = std::get_if<std::uint64_t*>(&ref)) {
    char* end = nullptr;
    errno = 0;
    if (text.empty() || text[0] == '-') fail("a non-negative integer");
    const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
    if (end != text.c_str() + text.size() || errno == ERANGE) fail("a non-negative integer");
    **u = v;
  } else if (auto* b = std::get_if<bool*>(&ref)) {
    if (text == "true") **b = true;
    else if (text == "false") **b = false;
    else fail("true or false");
  } else if (auto* s = std::get_if<std::string*>(&ref)) {
    **s = text;
  }
}

// Sets a field from the TOML value `node` of `file`; throws naming the file,
// line and setting.
void SetFromToml(const ConfigField& f, Config* cfg, const std::string& file, const toml::node& node) {
  const Ref ref = f.ref(*cfg);
  const std::string key = f.name();
  if (auto* d = std::get_if<double*>(&ref)) **d = TomlNumber(file, node, key);
  else if (auto* i = std::get_if<int*>(&ref)) **i = TomlInt(file, node, key);
  else if (auto* u = std::get_if<std::uint64_t*>(&ref)) **u = TomlUnsigned(file, node, key);
  else if (auto* b = std::get_if<bool*>(&ref)) **b = TomlBool(file, node, key);
  else if (auto* s = std::get_if<std::string*>(&ref)) **s = TomlString(file, node, key);
}

std::string ValueToToml(const Ref& ref) {
  if (auto* d = std::get_if<double*>(&ref)) {
    std::string s = FormatExact(**d);
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
    return s;
  }
  if (auto* i = std::get_if<int*>(&ref)) return std::to_string(**i);
  if (auto* u = std::get_if<std::uint64_t*>(&ref)) return std::to_string(**u);
  if (auto* b = std::get_if<bool*>(&ref)) return **b ? "true" : "false";
  if (auto* s = std::get_if<std::string*>(&ref)) {
    std::string q = "\"";
    for (char c : **s) {
      if (c == '"' || c == '\\') q += '\\';
      q += c;
    }
    return q + "\"";
  }
  return {};
}

}  // namespace

const std::vector<ConfigField>& ConfigFields() {
  static const std::vector<ConfigField> fields = MakeFields();
  return fields;
}

std::string ConfigField::Check(Config& cfg) const {
  return std::visit(
      [&](auto* value) -> std::string {
        using T = std::remove_pointer_t<decltype(value)>;
        // A TOML integer is signed 64-bit: a larger value could be set but
        // its config.toml could never be read again.
        if constexpr (std::is_same_v<T, std::uint64_t>)
          if (*value > kMaxConfigInteger)
            return name() + " = " + std::to_string(*value) + ": at most 2^63 - 1 = " +
                   std::to_string(kMaxConfigInteger) + ", the largest integer a config file holds";
        return range.Check(name(), *value);
      },
      ref(cfg));
}

std::string ConfigField::RangeText() const {
  if (range.kind() != Range::kAny) return range.Text();
  Config sample;  // the setting's type is all that is asked
  return std::visit(
      [](auto* value) -> std::string {
        using T = std::remove_pointer_t<decltype(value)>;
        if constexpr (std::is_same_v<T, double>) return "any finite number";
        if constexpr (std::is_same_v<T, int>) return "any integer";
        if constexpr (std::is_same_v<T, std::uint64_t>) return "any integer >= 0";
        if constexpr (std::is_same_v<T, bool>) return "true or false";
        return "any text";
      },
      ref(sample));
}

std::string Config::Validate() const {
  Config copy = *this;  // ConfigField::ref reads through a mutable Config; nothing is changed
  for (const ConfigField& f : ConfigFields())
    if (std::string err = f.Check(copy); !err.empty()) return err;
  // The rules between settings, once every setting is in its range (the
  // whole steps divide by vehicle.dt).
  for (const std::string& err :
       {vehicle.CheckRules(), path.CheckRules(), perturb.CheckRules(vehicle.dt), train.randomize.CheckRules(vehicle.dt),
        train.CheckRules(), train.learner.CheckRules(), shield.CheckRules(), eval.Validate()})
    if (!err.empty()) return err;
  return {};
}

namespace {

// Settings that were removed, each with the one value a loaded file may
// still give it: run folders and the shipped models' config.toml were
// written while they existed. That value is ignored; any other is an error.
struct RemovedSetting {
  const char* section;
  const char* key;
  std::int64_t only_value;
  const char* why;
};
const RemovedSetting kRemovedSettings[] = {
    {"train", "threads", 1, "one thread is the only path (docs/algorithms.md)"},
};

// True if section.key is a removed setting holding its one accepted value;
// throws if it is one holding another.
bool IsIgnoredRemovedSetting(const std::string& section, const std::string& key, const toml::node& value,
                             const std::string& where) {
  for (const RemovedSetting& r : kRemovedSettings) {
    if (section != r.section || key != r.key) continue;
    if (const auto v = value.as_integer(); v && v->get() == r.only_value) return true;
    throw Error(where + ": " + section + "." + key + " was removed: " + r.why + "; only " + key + " = " +
                std::to_string(r.only_value) + " is still accepted (and ignored)");
  }
  return false;
}

// One table's keys; a sub-table ([train.randomize]) is the section
// "train.randomize".
// The old name of a renamed section (CanonicalSection's inverse).
std::string AliasOf(const std::string& section) {
  for (const SectionAlias& a : kSectionAliases)
    if (section == a.name) return a.old_name;
  return section;
}

// `seen`: the settings this file has set so far, and where.
void LoadSection(const std::string& file, const std::string& section, const toml::table& table, Config* cfg,
                 ConfigOrigins* origins, ConfigOrigins* seen) {
  for (const auto& [key_key, value] : table) {
    const std::string key(key_key.str());
    const std::string at = TomlWhere(file, value);
    if (const toml::table* sub = value.as_table()) {
      const std::string name = section + "." + key;
      if (!KnownSection(name)) throw Error(at + ": unknown section [" + name + "]" + SectionHint(name));
      LoadSection(file, name, *sub, cfg, origins, seen);
      continue;
    }
    const ConfigField* f = FindField(section, key);
    if (!f && IsIgnoredRemovedSetting(section, key, value, at)) continue;
    if (!f) throw Error(at + ": unknown key '" + section + "." + key + "'" + DidYouMean(section + "." + key, FieldNames()));
    // A setting given under both a section's old and new name ([ddpg] and
    // [learner]): which one was meant is not clear.
    if (const auto earlier = seen->find(f->name()); earlier != seen->end())
      throw Error(at + ": " + f->name() + " is set twice in the file, also at " + earlier->second + " ([" +
                  AliasOf(f->section) + "] is the old name of [" + f->section + "])");
    (*seen)[f->name()] = at;
    SetFromToml(*f, cfg, file, value);
    if (origins) (*origins)[f->name()] = at;
  }
}

}  // namespace

namespace {

void LoadConfigTable(const std::string& file, const toml::table& root, Config* cfg, ConfigOrigins* origins) {
  ConfigOrigins seen;
  for (const auto& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    const std::string where = TomlWhere(file, section_node);
    if (!KnownSection(section))
      throw Error(where + ": unknown section [" + section + "]" + SectionHint(section));
    const toml::table* table = section_node.as_table();
    if (!table) throw Error(where + ": '" + section + "' must be a table ([" + section + "])");
    LoadSection(file, section, *table, cfg, origins, &seen);
  }
}

}  // namespace

void LoadConfigFile(const std::string& file, Config* cfg, ConfigOrigins* origins) {
  LoadConfigTable(file, ParseTomlFile(file), cfg, origins);
}

void LoadConfigText(const std::string& text, const std::string& where, Config* cfg) {
  LoadConfigTable(where, ParseTomlText(text, where), cfg, nullptr);
}

void ApplyOverride(const std::string& assignment, Config* cfg) {
  const std::string where = "--set " + assignment;
  const auto eq = assignment.find('=');
  if (eq == std::string::npos) throw Error(where + ": expected section.key=value");
  const std::string name = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  const auto dot = name.rfind('.');  // sections may hold dots themselves (train.randomize)
  if (dot == std::string::npos) throw Error(where + ": expected section.key=value");
  const ConfigField* f = FindField(name.substr(0, dot), name.substr(dot + 1));
  if (!f) throw Error(where + ": unknown key '" + name + "'" + DidYouMean(name, FieldNames()));
  SetFromText(*f, cfg, value, where);
}

std::string ConfigToToml(const Config& cfg_in, TomlComments comments) {
  Config cfg = cfg_in;  // refs need a mutable Config; nothing is changed
  std::string out = "# pathfollow resolved configuration: every setting with its value.\n";
  std::string section;
  for (const ConfigField& f : ConfigFields()) {
    if (f.section != section) {
      section = f.section;
      out += "\n[" + section + "]\n";
    }
    out += "# " + f.help + "\n";
    if (comments == TomlComments::kHelpAndRanges) out += "# allowed: " + f.RangeText() + "\n";
    out += f.key + " = " + ValueToToml(f.ref(cfg)) + "\n";
  }
  return out;
}

PathFollowEnv MakeEnv(const Config& cfg) { return PathFollowEnv(cfg.vehicle, cfg.env, cfg.path, cfg.perturb); }

Config ResolveConfig(const std::string& file, const std::vector<std::string>& overrides) {
  Config cfg;
  ConfigOrigins origins;
  try {
    if (!file.empty()) LoadConfigFile(file, &cfg, &origins);
    for (const std::string& o : overrides) {
      ApplyOverride(o, &cfg);
      origins[CanonicalSetting(o.substr(0, o.find('=')))] = "--set " + o;
    }
  } catch (const Error& e) {
    throw Error(OneLine(e.what()));  // keys and values quoted in it may hold line breaks
  }
  const std::string err = cfg.Validate();
  if (err.empty()) return cfg;
  // Validation messages start with the key they are about ("section.key = ...").
  const auto it = origins.find(err.substr(0, err.find(' ')));
  throw Error(OneLine((it != origins.end() ? it->second : std::string("config")) + ": " + err));
}

}  // namespace pf
