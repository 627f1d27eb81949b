// Strict reading of JSON from files (policy-file headers and settings,
// docs/reliability.md): nlohmann::json silently keeps the last of duplicate
// keys and converts numbers with a plain cast (1e300 to int is undefined
// behaviour, 128.5 truncates); these helpers refuse both.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace pf {

// The JSON text of `j` for a file (indent < 0: one line). A string that is
// not UTF-8 (a file name given in another encoding) is written with U+FFFD
// for its bad bytes instead of failing the whole write.
template <typename Json>
std::string DumpJson(const Json& j, int indent = -1) {
  return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

// Parses `text`; throws pf::Error "<where>: ..." if it is not JSON or if any
// object holds a key twice (naming the key).
nlohmann::json ParseJsonStrict(std::string_view text, const std::string& where);

// j[key] as an integer in [lo, hi]. Accepts JSON integers, and numbers with
// an integral value ("128.0"); refuses anything else, naming `where` and
// `name` (e.g. "actor.hidden").
std::int64_t JsonInt(const nlohmann::json& j, const char* key, std::int64_t lo, std::int64_t hi,
                     const std::string& where, const std::string& name);

// j[key] as a finite number; refuses strings, booleans, null, non-finite.
double JsonFinite(const nlohmann::json& j, const char* key, const std::string& where, const std::string& name);

}  // namespace pf
