#include "study/describe.h"

#include <variant>

#include <nlohmann/json.hpp>

#include "agent/policy_file.h"
#include "common/checksum.h"
#include "common/io.h"
#include "common/json_strict.h"

namespace pf {

namespace {

// The config section named like the controller ([pure_pursuit], [stanley],
// [mpc]) as a JSON object; empty for a controller without one.
nlohmann::ordered_json ControllerSettings(const Config& cfg, const std::string& controller) {
  nlohmann::ordered_json settings = nlohmann::ordered_json::object();
  Config copy = cfg;  // ConfigField::ref gives access through a mutable Config
  for (const ConfigField& f : ConfigFields()) {
    if (f.section != controller) continue;
    std::visit([&](auto* value) { settings[f.key] = *value; }, f.ref(copy));
  }
  return settings;
}

}  // namespace

Provenance DescribeEvaluation(const Config& cfg, const std::string& controller_name, const std::string& policy_file,
                              const std::string& path_file) {
  Provenance p;
  if (policy_file.empty()) {
    p.controller = controller_name;
    p.settings_json = DumpJson(ControllerSettings(cfg, controller_name));
  } else {
    p.policy_file = policy_file;
    const std::string bytes = ReadFile(policy_file, kPolicyFileLimit);
    p.policy_sha256 = Sha256Hex(bytes);
    const TensorFile f = DecodeSafetensors(bytes, policy_file);
    if (const auto it = f.metadata.find("selection"); it != f.metadata.end()) p.policy_selection = it->second;
  }
  if (!path_file.empty()) {
    p.path_file = path_file;
    p.path_sha256 = Sha256Hex(ReadFile(path_file, kPathFileLimit));
  } else {
    p.first_seed = cfg.eval.first_seed;
    p.tracks = cfg.eval.tracks;
  }
  p.config_sha256 = Sha256Hex(ConfigToToml(cfg));
  return p;
}

namespace {

std::vector<Provenance::PathRecord> HashPaths(const std::vector<NamedPath>& paths) {
  std::vector<Provenance::PathRecord> out;
  for (const NamedPath& p : paths) out.push_back({p.file, Sha256Hex(ReadFile(p.file, kPathFileLimit))});
  return out;
}

}  // namespace

void DescribePathFolder(const std::string& folder, const std::vector<NamedPath>& paths, Provenance* p) {
  p->path_file.clear();
  p->path_sha256.clear();
  p->paths_folder = folder;
  p->paths = HashPaths(paths);
  p->first_seed = 0;
  p->tracks = 0;
}

std::string RobustnessProvenanceJson(const Config& cfg, const std::vector<std::string>& policy_files,
                                     const std::string& conditions_file, const std::string& version,
                                     const std::string& command_line, const std::string& paths_folder,
                                     const std::vector<NamedPath>& paths) {
  nlohmann::ordered_json j;
  if (!version.empty()) j["pathfollow_version"] = version;
  if (!command_line.empty()) j["command"] = command_line;
  nlohmann::ordered_json policies = nlohmann::ordered_json::array();
  for (const std::string& f : policy_files) policies.push_back({{"file", f}, {"sha256", Sha256Hex(ReadFile(f, kPolicyFileLimit))}});
  j["policies"] = policies;
  if (conditions_file.empty())
    j["conditions"] = "built-in";
  else
    j["conditions"] = {{"file", conditions_file}, {"sha256", Sha256Hex(ReadFile(conditions_file, kConfigFileLimit))}};
  if (paths.empty()) {
    j["test_tracks"] = {{"first_seed", cfg.eval.first_seed}, {"count", cfg.eval.tracks}};
  } else {
    nlohmann::ordered_json files = nlohmann::ordered_json::array();
    for (const Provenance::PathRecord& r : HashPaths(paths)) files.push_back({{"file", r.file}, {"sha256", r.sha256}});
    j["paths"] = {{"folder", paths_folder}, {"files", files}};
  }
  j["config_sha256"] = Sha256Hex(ConfigToToml(cfg));
  return DumpJson(j);
}

}  // namespace pf
