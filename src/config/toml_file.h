// Reads a TOML file and the typed values in it, for every TOML reader (the
// config loader, the robustness conditions file, the sweep file). Each
// problem is a one-line pf::Error "FILE:LINE: ..." naming the key, LINE the
// line toml++ gives the value.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "common/error.h"
#include "common/io.h"

namespace pf {

// Parses TOML text read from `where`; a syntax error becomes pf::Error
// "WHERE:LINE: ...".
inline toml::table ParseTomlText(const std::string& text, const std::string& where) {
  try {
    return toml::parse(text, where);
  } catch (const toml::parse_error& e) {
    throw Error(where + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
}

// Parses a file; a syntax error becomes pf::Error "FILE:LINE: ...".
inline toml::table ParseTomlFile(const std::string& file) {
  return ParseTomlText(ReadFile(file, kConfigFileLimit), file);
}

// "FILE:LINE" of a value.
inline std::string TomlWhere(const std::string& file, const toml::node& node) {
  return file + ":" + std::to_string(node.source().begin.line);
}

// "a string", "an integer", ...: a value's type as messages name it.
inline std::string TomlTypeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    default: return "nothing";
  }
}

// Throws pf::Error "FILE:LINE: KEY WHAT".
[[noreturn]] inline void TomlFail(const std::string& file, const toml::node& node, const std::string& key,
                                  const std::string& what) {
  throw Error(TomlWhere(file, node) + ": " + key + " " + what);
}

// Throws pf::Error "FILE:LINE: KEY expects TYPE, got <the value's type>".
[[noreturn]] inline void TomlWrongType(const std::string& file, const toml::node& node, const std::string& key,
                                       const char* type) {
  TomlFail(file, node, key, std::string("expects ") + type + ", got " + TomlTypeName(node));
}

// The value of `key` as one type; pf::Error naming file, line and key if it
// is another.
inline std::string TomlString(const std::string& file, const toml::node& node, const std::string& key) {
  if (const auto* v = node.as_string()) return v->get();
  TomlWrongType(file, node, key, "a string");
}

inline bool TomlBool(const std::string& file, const toml::node& node, const std::string& key) {
  if (const auto* v = node.as_boolean()) return v->get();
  TomlWrongType(file, node, key, "true or false");
}

inline std::int64_t TomlInteger(const std::string& file, const toml::node& node, const std::string& key) {
  if (const auto* v = node.as_integer()) return v->get();
  TomlWrongType(file, node, key, "an integer");
}

// An integer that an int holds ("KEY = N is out of range" if it does not).
inline int TomlInt(const std::string& file, const toml::node& node, const std::string& key) {
  const std::int64_t v = TomlInteger(file, node, key);
  if (v < -2147483647LL || v > 2147483647LL) TomlFail(file, node, key, "= " + std::to_string(v) + " is out of range");
  return static_cast<int>(v);
}

// A non-negative integer ("KEY must be >= 0" if it is negative).
inline std::uint64_t TomlUnsigned(const std::string& file, const toml::node& node, const std::string& key) {
  const std::int64_t v = TomlInteger(file, node, key);
  if (v < 0) TomlFail(file, node, key, "must be >= 0");
  return static_cast<std::uint64_t>(v);
}

// A finite number, integer or floating-point.
inline double TomlNumber(const std::string& file, const toml::node& node, const std::string& key) {
  if (const auto* v = node.as_integer()) return static_cast<double>(v->get());
  const auto* v = node.as_floating_point();
  if (!v) TomlWrongType(file, node, key, "a number");
  if (!std::isfinite(v->get())) TomlFail(file, node, key, "must be finite");
  return v->get();
}

// An array of strings (each entry named "KEY entry" in messages).
inline std::vector<std::string> TomlStrings(const std::string& file, const toml::node& node, const std::string& key) {
  const auto* array = node.as_array();
  if (!array) TomlWrongType(file, node, key, "an array of strings");
  std::vector<std::string> out;
  for (const toml::node& entry : *array) out.push_back(TomlString(file, entry, key + " entry"));
  return out;
}

}  // namespace pf
