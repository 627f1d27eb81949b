#include "agent/residual.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/json_strict.h"

namespace pf {

const RangeTable<ResidualParams>& ResidualParams::Ranges() {
  using P = ResidualParams;
  static const RangeTable<P> table = {
      {"agent.residual_base", &P::base, Range::OneOf({"none", "stanley", "pure_pursuit", "mpc"})},
      {"agent.residual_steer", &P::steer, Range::OpenLow(0.0, 2.0)},
      {"agent.residual_accel", &P::accel, Range::OpenLow(0.0, 2.0)},
      {"agent.residual_told_true", &P::told_true, Range::Closed(0.0, 1.0)},
  };
  return table;
}

std::string ResidualParams::Validate() const { return CheckRanges(*this, Ranges()); }

namespace {

// A table's key without its section ("stanley.k" -> "k").
std::string KeyOf(const char* name) {
  const std::string n = name;
  const auto dot = n.rfind('.');
  return dot == std::string::npos ? n : n.substr(dot + 1);
}

template <typename S>
void FieldsToJson(const S& s, const RangeTable<S>& table, nlohmann::ordered_json* out) {
  for (const FieldRange<S>& f : table)
    std::visit([&](auto member) { (*out)[KeyOf(f.name)] = s.*member; }, f.member);
}

// Reads every field of `table` from `j` (each must be present, of its type).
template <typename S>
void FieldsFromJson(const nlohmann::json& j, const RangeTable<S>& table, const std::string& at, S* s,
                    std::set<std::string>* seen) {
  for (const FieldRange<S>& f : table) {
    const std::string key = KeyOf(f.name);
    seen->insert(key);
    if (!j.contains(key)) throw Error(at + ": '" + key + "' is missing");
    const nlohmann::json& v = j[key];
    std::visit(
        [&](auto member) {
          using T = std::decay_t<decltype(s->*member)>;
          if constexpr (std::is_same_v<T, double>) {
            s->*member = JsonFinite(j, key.c_str(), at, key);
          } else if constexpr (std::is_same_v<T, int>) {
            s->*member = static_cast<int>(JsonInt(j, key.c_str(), std::numeric_limits<int>::min(),
                                                  std::numeric_limits<int>::max(), at, key));
          } else if constexpr (std::is_same_v<T, std::uint64_t>) {
            s->*member = static_cast<std::uint64_t>(
                JsonInt(j, key.c_str(), 0, std::numeric_limits<std::int64_t>::max(), at, key));
          } else if constexpr (std::is_same_v<T, bool>) {
            if (!v.is_boolean()) throw Error(at + ": '" + key + "' is not true / false");
            s->*member = v.get<bool>();
          } else {
            if (!v.is_string()) throw Error(at + ": '" + key + "' is not a string");
            s->*member = v.get<std::string>();
          }
        },
        f.member);
  }
}

// A controller's settings: its own table and its speed controller's.
// (the MPC's: its state filter's too).
template <typename P>
nlohmann::ordered_json ControllerToJson(const P& p) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  FieldsToJson(p, P::Ranges(), &j);
  FieldsToJson(p.speed, SpeedControlParams::Ranges(), &j);
  if constexpr (std::is_same_v<P, MpcParams>) FieldsToJson(p.kalman, KalmanParams::Ranges(), &j);
  return j;
}

// The MPC's settings as a file written before its state filter holds them:
// none of the filter's, which then has its defaults and is off.
nlohmann::json WithFilterDefaults(const nlohmann::json& j) {
  bool any = j.contains("estimator");
  for (const FieldRange<KalmanParams>& f : KalmanParams::Ranges()) any = any || j.contains(KeyOf(f.name));
  if (any) return j;
  nlohmann::json out = j;
  const MpcParams defaults;
  out["estimator"] = defaults.estimator;
  nlohmann::ordered_json filter = nlohmann::ordered_json::object();
  FieldsToJson(defaults.kalman, KalmanParams::Ranges(), &filter);
  for (const auto& item : filter.items()) out[item.key()] = item.value();
  return out;
}

template <typename P>
P ControllerFromJson(const nlohmann::json& given, const std::string& at) {
  if (!given.is_object()) throw Error(at + ": not an object");
  P p;
  std::set<std::string> seen;
  const nlohmann::json j = std::is_same_v<P, MpcParams> ? WithFilterDefaults(given) : given;
  FieldsFromJson(j, P::Ranges(), at, &p, &seen);
  FieldsFromJson(j, SpeedControlParams::Ranges(), at, &p.speed, &seen);
  if constexpr (std::is_same_v<P, MpcParams>) FieldsFromJson(j, KalmanParams::Ranges(), at, &p.kalman, &seen);
  for (const auto& item : j.items())
    if (!seen.count(item.key())) throw Error(at + ": unknown setting '" + item.key() + "'");
  return p;
}

}  // namespace

nlohmann::ordered_json MpcToJson(const MpcParams& p) { return ControllerToJson(p); }

MpcParams MpcFromJson(const nlohmann::json& j, const std::string& at) {
  MpcParams p = ControllerFromJson<MpcParams>(j, at);
  if (const std::string err = p.Validate(); !err.empty()) throw Error(at + ": " + err);
  return p;
}

nlohmann::ordered_json ResidualToJson(const ResidualSettings& s) {
  nlohmann::ordered_json j;
  j["base"] = s.params.base;
  j["steer"] = s.params.steer;
  j["accel"] = s.params.accel;
  if (s.params.told_true > 0) j["told_true"] = s.params.told_true;
  if (s.params.base == "stanley") j["stanley"] = ControllerToJson(s.stanley);
  if (s.params.base == "pure_pursuit") j["pure_pursuit"] = ControllerToJson(s.pure_pursuit);
  if (s.params.base == "mpc") j["mpc"] = ControllerToJson(s.mpc);
  return j;
}

ResidualSettings ResidualFromJson(const nlohmann::json& j, const std::string& where) {
  const std::string at = where + ": 'residual'";
  if (!j.is_object()) throw Error(at + " is not an object");
  ResidualSettings s;
  if (!j.contains("base") || !j["base"].is_string()) throw Error(at + ": 'base' is missing or not a string");
  s.params.base = j["base"].get<std::string>();
  s.params.steer = JsonFinite(j, "steer", at, "steer");
  s.params.accel = JsonFinite(j, "accel", at, "accel");
  if (j.contains("told_true")) s.params.told_true = JsonFinite(j, "told_true", at, "told_true");
  if (const std::string err = s.params.Validate(); !err.empty()) throw Error(at + ": " + err);
  if (!s.params.active()) throw Error(at + ": 'base' = \"none\" in a residual policy");
  const std::string& base = s.params.base;
  for (const auto& item : j.items())
    if (item.key() != "base" && item.key() != "steer" && item.key() != "accel" && item.key() != "told_true" &&
        item.key() != base)
      throw Error(at + ": unknown setting '" + item.key() + "'");
  if (!j.contains(base)) throw Error(at + ": the settings of its base '" + base + "' are missing");
  const std::string bat = at + "." + base;
  std::string err;
  if (base == "stanley") {
    s.stanley = ControllerFromJson<StanleyParams>(j[base], bat);
    err = s.stanley.Validate();
  } else if (base == "pure_pursuit") {
    s.pure_pursuit = ControllerFromJson<PurePursuitParams>(j[base], bat);
    err = s.pure_pursuit.Validate();
  } else {
    s.mpc = ControllerFromJson<MpcParams>(j[base], bat);
    err = s.mpc.Validate();
  }
  if (!err.empty()) throw Error(at + ": " + err);
  return s;
}

ResidualBase::ResidualBase(const ResidualSettings& s) : s_(s) {
  if (const std::string err = s.params.Validate(); !err.empty()) throw Error(err);
  if (s.params.base == "stanley") {
    base_ = std::make_unique<StanleyController>(s.stanley);
  } else if (s.params.base == "pure_pursuit") {
    base_ = std::make_unique<PurePursuitController>(s.pure_pursuit);
  } else if (s.params.base == "mpc") {
    base_ = std::make_unique<MpcController>(s.mpc);
  } else {
    throw Error("agent.residual_base = \"none\": no base controller");
  }
}

Action ResidualBase::Combine(const Action& base, const Action& correction) const {
  const double scale[2] = {s_.params.steer, s_.params.accel};
  Action a;
  for (int i = 0; i < 2; ++i) a[i] = std::clamp(base[i] + scale[i] * std::clamp(correction[i], -1.0, 1.0), -1.0, 1.0);
  return a;
}

}  // namespace pf
