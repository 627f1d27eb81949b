#include "common/json_strict.h"

#include <cmath>
#include <set>
#include <vector>

#include "common/error.h"

namespace pf {

nlohmann::json ParseJsonStrict(std::string_view text, const std::string& where) {
  std::vector<std::set<std::string>> keys;  // one set per open object
  std::string duplicate;
  const nlohmann::json::parser_callback_t check = [&](int, nlohmann::json::parse_event_t event,
                                                       nlohmann::json& parsed) {
    switch (event) {
      case nlohmann::json::parse_event_t::object_start:
        keys.emplace_back();
        break;
      case nlohmann::json::parse_event_t::object_end:
        if (!keys.empty()) keys.pop_back();
        break;
      case nlohmann::json::parse_event_t::key:
        if (!keys.empty() && !keys.back().insert(parsed.get<std::string>()).second && duplicate.empty())
          duplicate = parsed.get<std::string>();
        break;
      default:
        break;
    }
    return true;
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.begin(), text.end(), check);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": not JSON (" + e.what() + ")");
  }
  if (!duplicate.empty()) throw Error(where + ": duplicate key '" + duplicate + "'");
  return j;
}

namespace {

const nlohmann::json& Member(const nlohmann::json& j, const char* key, const std::string& where,
                             const std::string& name) {
  if (!j.is_object()) throw Error(where + ": '" + name + "': its parent is not an object");
  const auto it = j.find(key);
  if (it == j.end()) throw Error(where + ": '" + name + "' is missing");
  return *it;
}

}  // namespace

std::int64_t JsonInt(const nlohmann::json& j, const char* key, std::int64_t lo, std::int64_t hi,
                     const std::string& where, const std::string& name) {
  const nlohmann::json& v = Member(j, key, where, name);
  const std::string range = " [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (hi < 0 || u > static_cast<std::uint64_t>(hi))
      throw Error(where + ": '" + name + "' = " + v.dump() + " is not in" + range);
    return static_cast<std::int64_t>(u);
  }
  if (v.is_number_integer()) {
    const auto i = v.get<std::int64_t>();
    if (i < lo || i > hi) throw Error(where + ": '" + name + "' = " + v.dump() + " is not in" + range);
    return i;
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    // Compare as doubles before any conversion (a cast out of range is UB).
    if (!std::isfinite(d) || d != std::floor(d))
      throw Error(where + ": '" + name + "' = " + v.dump() + " is not an integer");
    if (std::fabs(d) >= 9.0e18 || d < static_cast<double>(lo) || d > static_cast<double>(hi))
      throw Error(where + ": '" + name + "' = " + v.dump() + " is not in" + range);
    return static_cast<std::int64_t>(d);
  }
  throw Error(where + ": '" + name + "' = " + v.dump() + " is not an integer");
}

double JsonFinite(const nlohmann::json& j, const char* key, const std::string& where, const std::string& name) {
  const nlohmann::json& v = Member(j, key, where, name);
  if (!v.is_number()) throw Error(where + ": '" + name + "' = " + v.dump() + " is not a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw Error(where + ": '" + name + "' is not finite");
  return d;
}

}  // namespace pf
