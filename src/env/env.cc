#include "env/env.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace pf {

const char* EndReasonName(EndReason r) {
  switch (r) {
    case EndReason::kNone: return "none";
    case EndReason::kCteExceeded: return "cte_exceeded";
    case EndReason::kStopped: return "stopped";
    case EndReason::kPathCompleted: return "path_completed";
    case EndReason::kTimeLimit: return "time_limit";
  }
  return "unknown";
}

const RangeTable<RewardParams>& RewardParams::Ranges() {
  using P = RewardParams;
  static const RangeTable<P> table = {
      {"reward.cte_max", &P::cte_max, Range::Above(0.0).Unit("m")},
      {"reward.base", &P::base, Range::Any()},
      {"reward.w_cte", &P::w_cte, Range::AtLeast(0.0)},
      {"reward.w_steer", &P::w_steer, Range::AtLeast(0.0)},
      {"reward.w_speed", &P::w_speed, Range::AtLeast(0.0)},
      {"reward.w_accel", &P::w_accel, Range::AtLeast(0.0)},
      {"reward.speed_err_max", &P::speed_err_max, Range::Above(0.0)},
      {"reward.speed_err_penalty", &P::speed_err_penalty, Range::AtLeast(0.0)},
  };
  return table;
}

std::string RewardParams::Validate() const { return CheckRanges(*this, Ranges()); }

const RangeTable<EnvParams>& EnvParams::Ranges() {
  using P = EnvParams;
  static const RangeTable<P> table = {
      {"env.cte_terminate", &P::cte_terminate, Range::OpenLow(0.0, 100.0).Unit("m")},
      {"env.time_limit_factor", &P::time_limit_factor, Range::Closed(1.0, 100.0)},
      {"env.action_history", &P::action_history, Range::Closed(0, kMaxActionHistory)},
      {"env.lookahead_past_end", &P::lookahead_past_end, Range::OneOf({"repeat", "extend"})},
  };
  return table;
}

std::string EnvParams::Validate() const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  return reward.Validate();
}

PathFollowEnv::PathFollowEnv(const VehicleParams& vehicle, const EnvParams& env, const PathGenParams& gen,
                             const PerturbParams& perturb)
    : vehicle_(vehicle), params_(env), gen_(gen), path_(gen, vehicle, env.time_limit_factor) {
  for (const std::string& err : {vehicle.Validate(), env.Validate(), gen.Validate()})
    if (!err.empty()) throw Error(err);
  SetPerturb(perturb);
}

void PathFollowEnv::SetPerturb(const PerturbParams& perturb) {
  if (const std::string err = perturb.Validate(vehicle_.dt); !err.empty()) throw Error(err);
  perturb_ = perturb;
  true_vehicle_ = vehicle_;
  true_vehicle_.wheelbase = vehicle_.wheelbase * perturb.wheelbase_scale;
  true_vehicle_.dynamic.mass = vehicle_.dynamic.mass * perturb.mass_scale;
  true_vehicle_.dynamic.yaw_inertia = vehicle_.dynamic.yaw_inertia * perturb.mass_scale;
  dynamic_ = true_vehicle_.model == "dynamic";
  if (dynamic_)
    if (const std::string err = true_vehicle_.dynamic.Validate(true_vehicle_.wheelbase); !err.empty())
      throw Error("the perturbed car: " + err);
  dead_time_.Configure(perturb.DelaySteps(vehicle_.dt));
  actuators_.Configure(true_vehicle_, perturb);
  sensors_.Configure(perturb);
}

void PathFollowEnv::Reset(std::uint64_t seed) {
  path_.Generate(seed);
  StartEpisode(seed);
}

void PathFollowEnv::Reset(const Path& path, std::uint64_t noise_seed) {
  const std::string err = path.Validate();
  if (!err.empty()) throw Error("path: " + err);
  path_.Assign(path);
  StartEpisode(noise_seed);
}

void PathFollowEnv::StartEpisode(std::uint64_t noise_seed) {
  path_.Provide(3);  // the trackers project onto the first segment
  const Path& path = path_.partial();
  tracker_.Reset(&path);
  est_tracker_.Reset(&path);
  state_ = VehicleState{};
  state_.x = path.x[0];
  state_.y = path.y[0];
  state_.theta = std::atan2(path.y[1] - path.y[0], path.x[1] - path.x[0]);
  state_.v = path.v_ref[0];
  state_.delta = 0.0;
  steps_ = 0;
  done_ = false;
  started_ = true;
  last_action_ = {0.0, 0.0};
  applied_action_ = {0.0, 0.0};
  history_.fill(0.0);
  dead_time_.Reset();
  actuators_.Reset(state_.delta);
  dynamic_state_ = dynamic_ ? KinematicDynamicState(true_vehicle_.dynamic, true_vehicle_.wheelbase, perturb_.friction,
                                                    state_.delta, state_.v)
                            : DynamicState{};
  sensors_.Reset(noise_seed);
  const Projection& p = tracker_.projection();
  info_ = StepInfo{p.cte, p.v_ref, p.s, path.Progress(p), EndReason::kNone};
  Measure();
  ComputeObservation();
}

double PathFollowEnv::Reward(const RewardParams& r, double cte, double delta, double max_steer, double v,
                             double v_ref, double a1) {
  const double speed_err = std::abs(v - v_ref) / v_ref;
  double reward;
  if (cte > r.cte_max) {
    reward = -1.0;
  } else {
    reward = r.base - r.w_cte * cte - r.w_steer * std::abs(delta) / max_steer - r.w_speed * speed_err -
             r.w_accel * std::abs(a1);
  }
  if (speed_err > r.speed_err_max) reward -= r.speed_err_penalty;
  return reward;
}

StepResult PathFollowEnv::Step(const Action& action) {
  if (done_) throw Error("env.step: the episode has ended; call reset first");
  for (int i = 0; i < kActionSize; ++i)
    if (!std::isfinite(action[i]))
      throw Error("env.step: action[" + std::to_string(i) + "] is " + std::to_string(action[i]) +
                  "; actions must be finite numbers in [-1, 1]");
  const double a0 = std::clamp(action[0], -1.0, 1.0);
  const double a1 = std::clamp(action[1], -1.0, 1.0);
  last_action_ = {a0, a1};
  if (params_.action_history > 0) {
    std::copy_backward(history_.begin(), history_.begin() + action_history_size() - 2,
                       history_.begin() + action_history_size());
    history_[0] = a0;
    history_[1] = a1;
  }
  applied_action_ = dead_time_.Push(last_action_);
  AdvancePlant(applied_action_);
  ++steps_;
  const PathTracker::Window window = tracker_.SearchWindow(state_.x, state_.y);
  path_.ProvideSearchWindow(window);
  const Projection& p = tracker_.Update(state_.x, state_.y, window);

  StepResult r;
  r.reward = Reward(params_.reward, p.cte, state_.delta, vehicle_.max_steer(), state_.v, p.v_ref, a1);
  EndReason reason = EndReason::kNone;
  if (p.cte >= params_.cte_terminate) {
    reason = EndReason::kCteExceeded;
    r.terminated = true;
  } else if (state_.v <= 0.0) {
    reason = EndReason::kStopped;
    r.terminated = true;
  } else if (p.at_end()) {
    reason = EndReason::kPathCompleted;
    r.truncated = true;
  } else if (path_.TimeLimitReached(steps_)) {
    reason = EndReason::kTimeLimit;
    r.truncated = true;
  }
  done_ = r.done();
  info_ = StepInfo{p.cte, p.v_ref, p.s, p.at_end() ? 1.0 : path_.partial().Progress(p), reason};
  r.info = info_;
  Measure();
  ComputeObservation();
  return r;
}

void PathFollowEnv::AdvancePlant(const Action& applied) {
  const double delta_req = applied[0] * vehicle_.max_steer();
  const double a_req = applied[1] * vehicle_.max_accel;
  if (!perturb_.HasActuatorDynamics() && !dynamic_) {
    state_ = StepVehicle(true_vehicle_, state_, delta_req, a_req);
    return;
  }
  const ActuatorDynamics::Output u = actuators_.Step(delta_req, a_req, state_.delta);
  const double dt = true_vehicle_.dt;
  if (dynamic_) {
    StepDynamicBicycle(true_vehicle_.dynamic, true_vehicle_.wheelbase, perturb_.friction, dt, u.road_wheel, u.accel,
                       &state_, &dynamic_state_);
    state_.delta = u.next_delta;
    return;
  }
  VehicleState n;
  n.x = state_.x + state_.v * std::cos(state_.theta) * dt;
  n.y = state_.y + state_.v * std::sin(state_.theta) * dt;
  n.theta = state_.theta + state_.v * std::tan(u.road_wheel) / true_vehicle_.wheelbase * dt;
  n.v = state_.v + u.accel * dt;
  n.delta = u.next_delta;
  state_ = n;
}

void PathFollowEnv::Measure() {
  estimated_ = sensors_.Measure(state_);
  if (!sensors_.noisy()) return;
  const PathTracker::Window window = est_tracker_.SearchWindow(estimated_.x, estimated_.y);
  path_.ProvideSearchWindow(window);
  est_tracker_.Update(estimated_.x, estimated_.y, window);
}

void PathFollowEnv::ComputeObservation() {
  path_.ProvideLookahead(estimated_projection());
  BuildObservation(path_.partial(), estimated_projection(), estimated_, &obs_, params_.extend_lookahead());
}

}  // namespace pf
