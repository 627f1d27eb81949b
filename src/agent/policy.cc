#include "agent/policy.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "common/error.h"

namespace pf {

TensorFile ExportPolicy(const std::vector<nn::Tensor>& actor_tensors, const PolicySettings& s,
                        const std::string& config_toml) {
  TensorFile f;
  f.tensors = actor_tensors;
  nlohmann::ordered_json j;
  j["actor"] = {{"obs_dim", s.actor.obs_dim},
                {"hidden", s.actor.hidden},
                {"head_hidden", s.actor.head_hidden},
                {"batch_norm", s.actor.batch_norm}};
  j["obs_scaling"] = {{"position", s.scaling.position},
                      {"speed", s.scaling.speed},
                      {"v", s.scaling.v},
                      {"delta", s.scaling.delta}};
  if (s.action_history > 0) j["env"] = {{"action_history", s.action_history}};
  j["vehicle"] = {{"dt", s.vehicle.dt},
                  {"wheelbase", s.vehicle.wheelbase},
                  {"max_steer_deg", s.vehicle.max_steer_deg},
                  {"max_steer_rate_deg", s.vehicle.max_steer_rate_deg},
                  {"max_accel", s.vehicle.max_accel}};
  f.metadata["format"] = "pathfollow-policy";
  f.metadata["version"] = "1";
  f.metadata["settings"] = j.dump();
  f.metadata["config"] = config_toml;
  return f;
}

PolicySettings PolicySettingsFrom(const TensorFile& f, const std::string& where) {
  auto meta = [&](const std::string& key) -> const std::string& {
    auto it = f.metadata.find(key);
    if (it == f.metadata.end()) throw Error(where + ": not a pathfollow policy (metadata '" + key + "' missing)");
    return it->second;
  };
  if (meta("format") != "pathfollow-policy") throw Error(where + ": not a pathfollow policy file");
  if (meta("version") != "1") throw Error(where + ": policy format version " + meta("version") + " is not supported");
  PolicySettings s;
  try {
    const nlohmann::json j = nlohmann::json::parse(meta("settings"));
    const auto& a = j.at("actor");
    s.actor.obs_dim = a.at("obs_dim").get<int>();
    s.actor.hidden = a.at("hidden").get<int>();
    s.actor.head_hidden = a.at("head_hidden").get<int>();
    s.actor.batch_norm = a.at("batch_norm").get<bool>();
    const auto& sc = j.at("obs_scaling");
    s.scaling.position = sc.at("position").get<float>();
    s.scaling.speed = sc.at("speed").get<float>();
    s.scaling.v = sc.at("v").get<float>();
    s.scaling.delta = sc.at("delta").get<float>();
    const auto& v = j.at("vehicle");
    s.vehicle.dt = v.at("dt").get<double>();
    s.vehicle.wheelbase = v.at("wheelbase").get<double>();
    s.vehicle.max_steer_deg = v.at("max_steer_deg").get<double>();
    s.vehicle.max_steer_rate_deg = v.at("max_steer_rate_deg").get<double>();
    s.vehicle.max_accel = v.at("max_accel").get<double>();
    // Policies without an action history do not record one.
    if (j.contains("env")) {
      const auto& h = j.at("env").at("action_history");
      if (!h.is_number_integer() || h.get<long long>() < 0 || h.get<long long>() > kMaxActionHistory)
        throw Error(where + ": env.action_history must be an integer in [0, " + std::to_string(kMaxActionHistory) + "]");
      s.action_history = h.get<int>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": policy settings are malformed (" + std::string(e.what()) + ")");
  }
  const int expected = kObsSize + 2 * s.action_history;
  if (s.actor.obs_dim != expected)
    throw Error(where + ": policy expects " + std::to_string(s.actor.obs_dim) + " inputs, but " +
                std::to_string(kObsSize) + " observations and an action history of " +
                std::to_string(s.action_history) + " give " + std::to_string(expected));
  if (const std::string err = s.actor.Validate("policy actor."); !err.empty()) throw Error(where + ": " + err);
  if (const std::string err = s.vehicle.Validate(); !err.empty()) throw Error(where + ": " + err);
  return s;
}

namespace {

std::unique_ptr<nn::Policy> BuildPolicy(const std::vector<nn::Tensor>& tensors, const PolicySettings& s,
                                        const std::string& where) {
  for (const nn::Tensor& t : tensors)
    for (float x : t.data)
      if (!std::isfinite(x)) throw Error(where + ": policy tensor '" + t.name + "' holds a non-finite value");
  std::unique_ptr<nn::Policy> p;
  try {
    p = std::make_unique<nn::Policy>(tensors);
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
  const nn::ActorSettings& a = p->settings();
  if (a.obs_dim != s.actor.obs_dim || a.hidden != s.actor.hidden || a.head_hidden != s.actor.head_hidden ||
      a.batch_norm != s.actor.batch_norm)
    throw Error(where + ": the tensors do not match the actor settings recorded in the file");
  return p;
}

}  // namespace

PolicyController::PolicyController(const std::string& policy_file) {
  const TensorFile f = LoadTensorFile(policy_file);
  settings_ = PolicySettingsFrom(f, policy_file);
  policy_ = BuildPolicy(f.tensors, settings_, policy_file);
}

PolicyController::PolicyController(const std::vector<nn::Tensor>& actor_tensors, const PolicySettings& settings)
    : settings_(settings), policy_(BuildPolicy(actor_tensors, settings, "policy")) {}

Action PolicyController::ActOnObservation(const Observation& obs) {
  const int history_len = 2 * settings_.action_history;
  settings_.scaling.Apply(obs, history_.data(), history_len, obs_.data());
  float out[kActionSize];
  policy_->Act(obs_.data(), out);
  const Action a{static_cast<double>(out[0]), static_cast<double>(out[1])};
  if (history_len > 0) {
    // The environment's history holds the clipped actions, newest first.
    std::copy_backward(history_.begin(), history_.begin() + history_len - 2, history_.begin() + history_len);
    history_[0] = std::clamp(a[0], -1.0, 1.0);
    history_[1] = std::clamp(a[1], -1.0, 1.0);
  }
  return a;
}

Action PolicyController::Act(const ControlInput& in) { return ActOnObservation(in.observation); }

}  // namespace pf
