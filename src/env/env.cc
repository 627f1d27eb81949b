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

std::string RewardParams::Validate() const {
  auto bad = [](const char* f, double v, const char* why) {
    return std::string("env.reward.") + f + " = " + std::to_string(v) + ": " + why;
  };
  const double all[] = {cte_max, base, w_cte, w_steer, w_speed, w_accel, speed_err_max, speed_err_penalty};
  for (double v : all)
    if (!std::isfinite(v)) return "env.reward: all values must be finite";
  if (!(cte_max > 0.0)) return bad("cte_max", cte_max, "must be > 0 m");
  if (w_cte < 0 || w_steer < 0 || w_speed < 0 || w_accel < 0) return "env.reward: penalty weights must be >= 0";
  if (!(speed_err_max > 0.0)) return bad("speed_err_max", speed_err_max, "must be > 0");
  if (speed_err_penalty < 0.0) return bad("speed_err_penalty", speed_err_penalty, "must be >= 0");
  return {};
}

std::string EnvParams::Validate() const {
  if (!(cte_terminate > 0.0 && cte_terminate <= 100.0))
    return "env.cte_terminate = " + std::to_string(cte_terminate) + ": must be in (0, 100] m";
  if (!(time_limit_factor >= 1.0 && time_limit_factor <= 100.0))
    return "env.time_limit_factor = " + std::to_string(time_limit_factor) + ": must be in [1, 100]";
  return reward.Validate();
}

PathFollowEnv::PathFollowEnv(const VehicleParams& vehicle, const EnvParams& env, const PathGenParams& gen)
    : vehicle_(vehicle), params_(env), gen_(gen) {
  for (const std::string& err : {vehicle.Validate(), env.Validate(), gen.Validate()})
    if (!err.empty()) throw Error(err);
}

void PathFollowEnv::Reset(std::uint64_t seed) {
  path_ = GeneratePath(seed, gen_, vehicle_);
  StartEpisode();
}

void PathFollowEnv::Reset(const Path& path) {
  const std::string err = path.Validate();
  if (!err.empty()) throw Error("path: " + err);
  path_ = path;
  StartEpisode();
}

void PathFollowEnv::StartEpisode() {
  tracker_.Reset(&path_);
  state_ = VehicleState{};
  state_.x = path_.x[0];
  state_.y = path_.y[0];
  state_.theta = std::atan2(path_.y[1] - path_.y[0], path_.x[1] - path_.x[0]);
  state_.v = path_.v_ref[0];
  state_.delta = 0.0;
  steps_ = 0;
  time_limit_ = static_cast<int>(std::ceil(params_.time_limit_factor * path_.ReferenceTime() / vehicle_.dt));
  done_ = false;
  last_action_ = {0.0, 0.0};
  const Projection& p = tracker_.projection();
  info_ = StepInfo{p.cte, p.v_ref, p.s, p.s / path_.length(), EndReason::kNone};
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
  state_ = StepVehicle(vehicle_, state_, a0 * vehicle_.max_steer(), a1 * vehicle_.max_accel);
  ++steps_;
  const Projection& p = tracker_.Update(state_.x, state_.y);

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
  } else if (steps_ >= time_limit_) {
    reason = EndReason::kTimeLimit;
    r.truncated = true;
  }
  done_ = r.done();
  info_ = StepInfo{p.cte, p.v_ref, p.s, p.at_end() ? 1.0 : p.s / path_.length(), reason};
  r.info = info_;
  ComputeObservation();
  return r;
}

void PathFollowEnv::ComputeObservation() {
  const Projection& p = tracker_.projection();
  const std::size_t n = path_.size();
  // First waypoint with arc length greater than s.
  std::size_t first = p.segment + 1;
  while (first < n && path_.s[first] <= p.s) ++first;
  const double c = std::cos(state_.theta), s = std::sin(state_.theta);
  for (int k = 0; k < kLookaheadWaypoints; ++k) {
    const std::size_t i = std::min(first + static_cast<std::size_t>(k), n - 1);
    const double dx = path_.x[i] - state_.x, dy = path_.y[i] - state_.y;
    obs_[2 * k] = c * dx + s * dy;       // forward
    obs_[2 * k + 1] = -s * dx + c * dy;  // left
    obs_[2 * kLookaheadWaypoints + k] = state_.v - path_.v_ref[i];
  }
  obs_[3 * kLookaheadWaypoints] = state_.v;
  obs_[3 * kLookaheadWaypoints + 1] = state_.delta;
}

}  // namespace pf
