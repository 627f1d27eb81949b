// Reads and parses a TOML file; a syntax error becomes pf::Error "FILE:LINE: ...".
// Shared by the config loader and the robustness conditions file.
#pragma once

#include <string>

#include <toml++/toml.h>

#include "common/error.h"
#include "common/io.h"

namespace pf {

inline toml::table ParseTomlFile(const std::string& file) {
  const std::string text = ReadFile(file);
  try {
    return toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw Error(file + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
}

}  // namespace pf
