#include "agent/adaptive_mpc.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "agent/residual.h"
#include "common/error.h"
#include "common/json_strict.h"

namespace pf {

void ActuatorHistory::Reset(const VehicleState& est) {
  std::fill(rows_.begin(), rows_.end(), 0.0f);
  last_ = est;
}

void ActuatorHistory::Push(const Action& sent, const VehicleState& est, const VehicleParams& vp) {
  std::copy(rows_.begin() + 4, rows_.end(), rows_.begin());
  float* row = rows_.data() + rows_.size() - 4;
  row[0] = static_cast<float>(std::clamp(sent[0], -1.0, 1.0));
  row[1] = static_cast<float>(est.delta / vp.max_steer());
  row[2] = static_cast<float>(std::clamp(sent[1], -1.0, 1.0));
  row[3] = static_cast<float>((est.v - last_.v) / vp.dt / vp.max_accel);
  last_ = est;
}

ActuatorEstimator::ActuatorEstimator(const std::vector<nn::Tensor>& tensors, const EstimatorSettings& s) : s_(s) {
  net_ = std::make_unique<nn::Policy>(tensors);
  if (net_->settings().obs_dim != s.inputs())
    throw Error("actuator estimator: the network takes " + std::to_string(net_->settings().obs_dim) +
                " inputs, its window of " + std::to_string(s.window) + " steps gives " + std::to_string(s.inputs()));
}

std::array<double, 2> EstimatorTargets(const EstimatorSettings& s, double delay, double steer_lag) {
  return {2.0 * delay / s.max_delay - 1.0, 2.0 * steer_lag / s.max_steer_lag - 1.0};
}

std::array<double, 2> EstimatorValues(const EstimatorSettings& s, const float* out) {
  auto value = [](double y, double max) { return std::clamp(0.5 * (static_cast<double>(y) + 1.0), 0.0, 1.0) * max; };
  return {value(out[0], s.max_delay), value(out[1], s.max_steer_lag)};
}

std::array<double, 2> ActuatorEstimator::Estimate(const float* window) const {
  float out[2];
  net_->Act(window, out);
  if (!std::isfinite(out[0]) || !std::isfinite(out[1]))
    throw Error("actuator estimator: the estimate is not finite (the network overflows float32)");
  return EstimatorValues(s_, out);
}

MpcParams AdaptiveMpcParams(MpcParams mpc, const EstimatorSettings& s) {
  if (mpc.model != "kinematic")
    throw Error("mpc.model = \"" + mpc.model + "\": the adaptive MPC plans on the kinematic model with lags");
  mpc.delay_compensation = s.max_delay;  // the commands remembered; Retell chooses how many it predicts through
  if (!(mpc.steer_lag > 0.0)) mpc.steer_lag = 1e-3;  // the lag model (Retell sets the lags)
  return mpc;
}

AdaptiveMpcController::AdaptiveMpcController(const MpcParams& mpc, const EstimatorSettings& s,
                                             std::shared_ptr<const ActuatorEstimator> estimator,
                                             const PolicyParams& told)
    : mpc_(AdaptiveMpcParams(mpc, s)), s_(s), estimator_(std::move(estimator)), told_(told), history_(s.window) {
  if (const std::string err = told.Validate(); !err.empty()) throw Error(err);
  if (told.delay_compensation > s.max_delay + 1e-9)
    throw Error("policy.delay_compensation = " + FormatExact(told.delay_compensation) +
                ": beyond the adaptive MPC's largest dead time, " + FormatExact(s.max_delay) + " s");
}

void AdaptiveMpcController::Reset(const ControlInput& in) {
  mpc_.Reset(in);
  history_.Reset(in.state);
  last_sent_ = {0.0, 0.0};
  estimate_ = {told_.delay_compensation, told_.steer_lag};
  sum_ = {0.0, 0.0};
  count_ = 0;
  steps_ = 0;
}

Action AdaptiveMpcController::Act(const ControlInput& in) {
  if (steps_++ > 0) history_.Push(last_sent_, in.state, in.vehicle);
  // The car does not change within an episode: once the window is full of
  // this episode's steps (warmup), the estimate is the mean of the network's
  // estimates so far (one window's estimate jumps between neighbouring dead
  // times, and a plan that jumps with it is not the plan of any car); until
  // then the told values.
  if (estimator_ && steps_ > s_.warmup) {
    const std::array<double, 2> e = estimator_->Estimate(history_.data());
    ++count_;
    for (int i = 0; i < 2; ++i) {
      sum_[i] += e[i];
      estimate_[i] = sum_[i] / count_;
    }
  }
  mpc_.Retell(std::round(estimate_[0] / in.vehicle.dt) * in.vehicle.dt, estimate_[1], told_.accel_lag);
  last_sent_ = mpc_.Act(in);
  return last_sent_;
}

void AdaptiveMpcController::Sent(const Action& sent) {
  mpc_.Sent(sent);
  last_sent_ = sent;
}

TensorFile ExportAdaptiveMpc(const std::vector<nn::Tensor>& net, const EstimatorSettings& s, const MpcParams& mpc,
                             const std::string& config_toml) {
  TensorFile f;
  f.tensors = net;
  nlohmann::ordered_json j;
  j["estimator"] = {{"window", s.window},
                    {"warmup", s.warmup},
                    {"max_delay", s.max_delay},
                    {"max_steer_lag", s.max_steer_lag}};
  j["mpc"] = MpcToJson(mpc);
  f.metadata["format"] = "pathfollow-adaptive-mpc";
  f.metadata["version"] = "1";
  f.metadata["settings"] = DumpJson(j);
  f.metadata["config"] = config_toml;
  return f;
}

AdaptiveMpcFile ReadAdaptiveMpc(const TensorFile& f, const std::string& where) {
  auto meta = [&](const std::string& key) -> const std::string& {
    auto it = f.metadata.find(key);
    if (it == f.metadata.end()) throw Error(where + ": metadata '" + key + "' missing");
    return it->second;
  };
  if (meta("format") != "pathfollow-adaptive-mpc") throw Error(where + ": not an adaptive MPC file");
  if (meta("version") != "1") throw Error(where + ": adaptive MPC format version " + meta("version") + " is not supported");
  const std::string at = where + ": settings";
  const nlohmann::json j = ParseJsonStrict(meta("settings"), at);
  if (!j.is_object() || !j.contains("estimator") || !j["estimator"].is_object() || !j.contains("mpc"))
    throw Error(at + ": 'estimator' or 'mpc' is missing");
  for (const auto& item : j.items())
    if (item.key() != "estimator" && item.key() != "mpc") throw Error(at + ": unknown setting '" + item.key() + "'");
  const nlohmann::json& e = j["estimator"];
  for (const auto& item : e.items())
    if (item.key() != "window" && item.key() != "warmup" && item.key() != "max_delay" &&
        item.key() != "max_steer_lag")
      throw Error(at + ": unknown setting 'estimator." + item.key() + "'");
  AdaptiveMpcFile out;
  out.estimator.window = static_cast<int>(JsonInt(e, "window", 1, 200, at, "estimator.window"));
  out.estimator.warmup = static_cast<int>(JsonInt(e, "warmup", 0, 10000, at, "estimator.warmup"));
  out.estimator.max_delay = JsonFinite(e, "max_delay", at, "estimator.max_delay");
  out.estimator.max_steer_lag = JsonFinite(e, "max_steer_lag", at, "estimator.max_steer_lag");
  if (!(out.estimator.max_delay > 0.0 && out.estimator.max_delay <= 1.0))
    throw Error(at + ": 'estimator.max_delay' must be in (0, 1] s");
  if (!(out.estimator.max_steer_lag > 0.0 && out.estimator.max_steer_lag <= 2.0))
    throw Error(at + ": 'estimator.max_steer_lag' must be in (0, 2] s");
  out.mpc = MpcFromJson(j["mpc"], at + ": 'mpc'");
  for (const nn::Tensor& t : f.tensors)
    for (float x : t.data)
      if (!std::isfinite(x) || std::abs(x) > 1e4f)
        throw Error(where + ": tensor '" + t.name + "' holds a non-finite or implausibly large value");
  try {
    out.net = std::make_shared<const ActuatorEstimator>(f.tensors, out.estimator);
  } catch (const Error& err) {
    throw Error(where + ": " + err.what());
  }
  return out;
}

std::unique_ptr<Controller> LoadLearnedController(const std::string& file, const PolicyParams& params) {
  const TensorFile f = LoadTensorFile(file);
  const auto format = f.metadata.find("format");
  if (format != f.metadata.end() && format->second == "pathfollow-adaptive-mpc") {
    AdaptiveMpcFile a = ReadAdaptiveMpc(f, file);
    return std::make_unique<AdaptiveMpcController>(a.mpc, a.estimator, a.net, params);
  }
  return std::make_unique<PolicyController>(file, params);
}

}  // namespace pf
