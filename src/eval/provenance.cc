#include "eval/provenance.h"

#include <cctype>
#include <variant>

#include <nlohmann/json.hpp>

#include "common/io.h"
#include "common/json_strict.h"

namespace pf {

namespace {

bool NeedsQuoting(const std::string& arg) {
  if (arg.empty()) return true;
  for (char c : arg)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || std::string("-_./=,:+@%").find(c) != std::string::npos))
      return true;
  return false;
}

}  // namespace

std::string ProvenanceJson(const Provenance& p) {
  nlohmann::ordered_json j;
  if (!p.version.empty()) j["pathfollow_version"] = p.version;
  if (!p.command_line.empty()) j["command"] = p.command_line;
  if (p.policy_file.empty()) {
    j["controller"] = p.controller;
    j["controller_settings"] =
        p.settings_json.empty() ? nlohmann::ordered_json::object() : nlohmann::ordered_json::parse(p.settings_json);
  } else {
    j["policy"] = {{"file", p.policy_file}, {"sha256", p.policy_sha256}, {"selection", p.policy_selection}};
  }
  if (!p.path_file.empty()) {
    j["path"] = {{"file", p.path_file}, {"sha256", p.path_sha256}};
  } else if (!p.paths_folder.empty()) {
    nlohmann::ordered_json files = nlohmann::ordered_json::array();
    for (const Provenance::PathRecord& r : p.paths) files.push_back({{"file", r.file}, {"sha256", r.sha256}});
    j["paths"] = {{"folder", p.paths_folder}, {"files", files}};
  } else
    j["test_tracks"] = {{"first_seed", p.first_seed}, {"count", p.tracks}};
  j["config_sha256"] = p.config_sha256;
  return DumpJson(j);
}

std::string QuotedCommandLine(int argc, const char* const* argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i) line += ' ';
    if (!NeedsQuoting(arg)) {
      line += arg;
      continue;
    }
    line += '\'';
    for (char c : arg) line += c == '\'' ? std::string("'\\''") : std::string(1, c);
    line += '\'';
  }
  return line;
}

}  // namespace pf
