#include "agent/policy.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/io.h"
#include "common/json_strict.h"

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
  // Settings at the paper's values are not recorded: such files stay as before.
  if (s.action_history > 0) j["env"]["action_history"] = s.action_history;
  if (s.extend_lookahead) j["env"]["lookahead_past_end"] = "extend";
  if (s.residual) j["residual"] = ResidualToJson(*s.residual);
  j["vehicle"] = {{"dt", s.vehicle.dt},
                  {"wheelbase", s.vehicle.wheelbase},
                  {"max_steer_deg", s.vehicle.max_steer_deg},
                  {"max_steer_rate_deg", s.vehicle.max_steer_rate_deg},
                  {"max_accel", s.vehicle.max_accel}};
  f.metadata["format"] = "pathfollow-policy";
  f.metadata["version"] = "1";
  f.metadata["settings"] = DumpJson(j);
  f.metadata["config"] = config_toml;
  if (s.obs_stats) f.metadata["obs_stats"] = ObsStatsToJson(*s.obs_stats);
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
  const std::string at = where + ": policy settings";
  const nlohmann::json j = ParseJsonStrict(meta("settings"), at);
  auto section = [&](const char* key) -> const nlohmann::json& {
    if (!j.is_object() || !j.contains(key) || !j[key].is_object())
      throw Error(at + ": '" + std::string(key) + "' is missing or not an object");
    return j[key];
  };
  const nlohmann::json& a = section("actor");
  constexpr std::int64_t kMaxWidth = 1 << 20;  // far above any real network; Validate has the real bounds
  s.actor.obs_dim = static_cast<int>(JsonInt(a, "obs_dim", 1, kMaxWidth, at, "actor.obs_dim"));
  s.actor.hidden = static_cast<int>(JsonInt(a, "hidden", 1, kMaxWidth, at, "actor.hidden"));
  s.actor.head_hidden = static_cast<int>(JsonInt(a, "head_hidden", 1, kMaxWidth, at, "actor.head_hidden"));
  if (!a.contains("batch_norm") || !a["batch_norm"].is_boolean())
    throw Error(at + ": 'actor.batch_norm' is missing or not true / false");
  s.actor.batch_norm = a["batch_norm"].get<bool>();
  const nlohmann::json& sc = section("obs_scaling");
  // Each observation is multiplied by its scaling: it must be a positive
  // float (a double beyond float's range would overflow the conversion).
  auto scaling = [&](const char* key) {
    const std::string name = std::string("obs_scaling.") + key;
    const double d = JsonFinite(sc, key, at, name);
    if (!(d > 0) || d > static_cast<double>(std::numeric_limits<float>::max()) ||
        static_cast<float>(d) < std::numeric_limits<float>::min())
      throw Error(at + ": '" + name + "' = " + sc[key].dump() + " must be a positive float32");
    return static_cast<float>(d);
  };
  s.scaling.position = scaling("position");
  s.scaling.speed = scaling("speed");
  s.scaling.v = scaling("v");
  s.scaling.delta = scaling("delta");
  const nlohmann::json& v = section("vehicle");
  s.vehicle.dt = JsonFinite(v, "dt", at, "vehicle.dt");
  s.vehicle.wheelbase = JsonFinite(v, "wheelbase", at, "vehicle.wheelbase");
  s.vehicle.max_steer_deg = JsonFinite(v, "max_steer_deg", at, "vehicle.max_steer_deg");
  s.vehicle.max_steer_rate_deg = JsonFinite(v, "max_steer_rate_deg", at, "vehicle.max_steer_rate_deg");
  s.vehicle.max_accel = JsonFinite(v, "max_accel", at, "vehicle.max_accel");
  // Policies without an action history do not record one.
  if (j.contains("env")) {
    if (!j["env"].is_object()) throw Error(at + ": 'env' is not an object");
    const nlohmann::json& env = j["env"];
    for (const auto& item : env.items())
      if (item.key() != "action_history" && item.key() != "lookahead_past_end")
        throw Error(at + ": unknown setting 'env." + item.key() + "'");
    if (env.contains("action_history"))
      s.action_history = static_cast<int>(JsonInt(env, "action_history", 0, kMaxActionHistory, at, "env.action_history"));
    if (env.contains("lookahead_past_end")) {
      const nlohmann::json& mode = env["lookahead_past_end"];
      if (!mode.is_string() || (mode != "repeat" && mode != "extend"))
        throw Error(at + ": 'env.lookahead_past_end' = " + mode.dump() + " must be \"repeat\" or \"extend\"");
      s.extend_lookahead = mode == "extend";
    }
  }
  if (j.contains("residual")) s.residual = ResidualFromJson(j["residual"], at);
  for (const auto& item : j.items())
    if (item.key() != "actor" && item.key() != "obs_scaling" && item.key() != "vehicle" && item.key() != "env" &&
        item.key() != "residual")
      throw Error(at + ": unknown setting '" + item.key() + "'");
  const int expected = s.input_size();
  if (s.actor.obs_dim != expected)
    throw Error(where + ": policy expects " + std::to_string(s.actor.obs_dim) + " inputs, but " +
                std::to_string(kObsSize) + " observations and an action history of " +
                std::to_string(s.action_history) + (s.residual ? " and its base's action" : "") + " give " +
                std::to_string(expected));
  if (const std::string err = s.actor.Validate("policy actor."); !err.empty()) throw Error(where + ": " + err);
  if (const std::string err = s.vehicle.Validate(); !err.empty()) throw Error(where + ": " + err);
  if (const auto it = f.metadata.find("obs_stats"); it != f.metadata.end())
    s.obs_stats = ParseObsStats(it->second, where + ": obs_stats");
  if (const auto it = f.metadata.find("config"); it != f.metadata.end())
    s.algorithm = AlgorithmOfConfig(it->second, where + ": metadata 'config'");
  return s;
}

std::string AlgorithmOfConfig(const std::string& config_toml, const std::string& where) {
  // The config is the one ConfigToToml wrote: a line per setting, sections
  // as "[name]", strings in double quotes.
  auto trim = [](std::string t) {
    const auto b = t.find_first_not_of(" \t\r");
    const auto e = t.find_last_not_of(" \t\r");
    return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
  };
  std::string section;
  std::size_t begin = 0;
  while (begin <= config_toml.size()) {
    std::size_t end = config_toml.find('\n', begin);
    if (end == std::string::npos) end = config_toml.size();
    const std::string line = trim(config_toml.substr(begin, end - begin));
    begin = end + 1;
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') {
      section = trim(line.substr(1, line.find(']') == std::string::npos ? std::string::npos : line.find(']') - 1));
      continue;
    }
    const auto eq = line.find('=');
    if (section != "agent" || eq == std::string::npos || trim(line.substr(0, eq)) != "algorithm") continue;
    const std::string value = trim(line.substr(eq + 1));
    const bool quoted = value.size() >= 3 && value.front() == '"' && value.back() == '"';
    const std::string name = quoted ? value.substr(1, value.size() - 2) : std::string();
    const bool plain = !name.empty() && name.size() <= 32 &&
                       name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") == std::string::npos;
    if (!plain) throw Error(where + ": agent.algorithm = " + value + " is not a learner's name");
    return name;
  }
  return "ddpg";
}

namespace {

// The largest magnitude a weight or BatchNorm statistic of a policy file may
// have: trained values are of order 1; far beyond, the network overflows.
constexpr float kMaxPolicyValue = 1e4f;

}  // namespace

void CheckPolicyValues(const std::vector<nn::Tensor>& tensors, const std::string& where) {
  // Trained weights and BatchNorm statistics are of order 1 (the shipped
  // policies' largest is 2.8); values beyond kMaxPolicyValue are damage, and
  // would overflow float32 in the network (docs/reliability.md).
  for (const nn::Tensor& t : tensors)
    for (std::size_t k = 0; k < t.data.size(); ++k)
      if (std::abs(t.data[k]) > kMaxPolicyValue)
        throw Error(where + ": tensor '" + t.name + "' holds " + FormatExact(t.data[k]) + " at index " +
                    std::to_string(k) + ", beyond the +-" + FormatExact(kMaxPolicyValue) + " of any trained policy");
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

const RangeTable<PolicyParams>& PolicyParams::Ranges() {
  static const RangeTable<PolicyParams> table = {
      {"policy.delay_compensation", &PolicyParams::delay_compensation, DelayCompensationRange()},
      {"policy.steer_lag", &PolicyParams::steer_lag, RangeOf(MpcParams::Ranges(), &MpcParams::steer_lag)},
      {"policy.accel_lag", &PolicyParams::accel_lag, RangeOf(MpcParams::Ranges(), &MpcParams::accel_lag)},
  };
  return table;
}

std::string PolicyParams::Validate() const { return CheckRanges(*this, Ranges()); }

PolicyController::PolicyController(const std::string& policy_file, const PolicyParams& params)
    : params_(params), file_(policy_file) {
  if (const std::string err = params.Validate(); !err.empty()) throw Error(err);
  const TensorFile f = LoadTensorFile(policy_file);
  settings_ = PolicySettingsFrom(f, policy_file);
  CheckPolicyValues(f.tensors, policy_file);
  policy_ = BuildPolicy(f.tensors, settings_, policy_file);
  if (settings_.residual) base_ = std::make_unique<ResidualBase>(TellActuator(*settings_.residual, params_));
}

PolicyController::PolicyController(const std::vector<nn::Tensor>& actor_tensors, const PolicySettings& settings,
                                   const PolicyParams& params)
    : settings_(settings), params_(params), policy_(BuildPolicy(actor_tensors, settings, "policy")) {
  if (const std::string err = params.Validate(); !err.empty()) throw Error(err);
  if (settings_.residual) base_ = std::make_unique<ResidualBase>(TellActuator(*settings_.residual, params_));
}

ResidualSettings TellActuator(ResidualSettings s, const PolicyParams& p) {
  s.stanley.delay_compensation = p.delay_compensation;
  s.mpc.delay_compensation = p.delay_compensation;
  s.mpc.steer_lag = p.steer_lag;
  s.mpc.accel_lag = p.accel_lag;
  return s;
}

void PolicyController::Reset(const ControlInput& in) {
  history_.fill(0.0);
  // A residual policy's dead time is its base's (TellActuator).
  predictor_.Configure(base_ ? 0.0 : params_.delay_compensation, in.vehicle.dt);
  if (base_) base_->Reset(in);
  base_action_ = correction_ = Action{0.0, 0.0};
}

Action PolicyController::Forward(const Observation& obs, const double* history, const Action& base,
                                 Action* correction) {
  const int history_len = 2 * settings_.action_history;
  settings_.scaling.Apply(obs, history, history_len, obs_.data());
  if (base_) {
    obs_[kObsSize + history_len] = static_cast<float>(base[0]);
    obs_[kObsSize + history_len + 1] = static_cast<float>(base[1]);
  }
  float out[kActionSize];
  policy_->Act(obs_.data(), out);
  if (!std::isfinite(out[0]) || !std::isfinite(out[1]))
    throw Error("policy: the action for this observation is not finite (the network overflows float32)");
  Action a{static_cast<double>(out[0]), static_cast<double>(out[1])};
  if (base_) {
    *correction = a;
    a = base_->Combine(base, a);
  }
  return a;
}

Action PolicyController::ActOnObservation(const Observation& obs, const Action& base) {
  const int history_len = 2 * settings_.action_history;
  Action correction{0.0, 0.0};
  const Action a = Forward(obs, history_.data(), base, &correction);
  if (base_) {
    base_action_ = base;
    correction_ = correction;
  }
  if (history_len > 0) {
    // The environment's history holds the clipped actions, newest first.
    std::copy_backward(history_.begin(), history_.begin() + history_len - 2, history_.begin() + history_len);
    history_[0] = std::clamp(a[0], -1.0, 1.0);
    history_[1] = std::clamp(a[1], -1.0, 1.0);
  }
  return a;
}

Action PolicyController::ActOnAgentObservation(const Observation& obs, const double* history, const Action& base) {
  Action correction{0.0, 0.0};
  return Forward(obs, history, base, &correction);
}

Action PolicyController::Act(const ControlInput& in) {
  // A residual policy's base acts on the same input (with its own dead-time
  // compensation, if its settings have one) and is told the combined command.
  const Action base = base_ ? base_->Act(in) : Action{0.0, 0.0};
  const Action a = ActOnInput(in, base);
  if (base_) base_->Sent(a);
  return a;
}

Action PolicyController::ActOnInput(const ControlInput& in, const Action& base) {
  if (!predictor_.active() && !settings_.extend_lookahead) {
    acted_on_ = &in.observation;
    return ActOnObservation(in.observation, base);
  }
  if (!predictor_.active()) {
    // The input's observation follows the environment's settings; this
    // policy was trained on the extended look-ahead, so it builds its own.
    acted_on_ = &own_obs_;
    BuildObservation(in.path, in.projection, in.state, &own_obs_, true);
    return ActOnObservation(own_obs_, base);
  }
  acted_on_ = &own_obs_;
  // The policy sees the car as it will be when this command reaches it.
  const VehicleState ahead = predictor_.Predict(in.state, in.vehicle);
  BuildObservation(in.path, ProjectPredicted(in, ahead, predictor_.steps()), ahead, &own_obs_,
                   settings_.extend_lookahead);
  const Action a = ActOnObservation(own_obs_, base);
  predictor_.Record({std::clamp(a[0], -1.0, 1.0), std::clamp(a[1], -1.0, 1.0)});
  return a;
}

}  // namespace pf
