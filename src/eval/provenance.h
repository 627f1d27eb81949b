// What an evaluation drove, written into its results.json ("provenance") so
// that a results file names its inputs: the controller and its settings, or
// the policy file with its SHA-256; the path file with its SHA-256 or the
// test seeds; the SHA-256 of the resolved config.toml written beside it;
// the pathfollow version and the command line (filled in by the front end).
// Every hash is of the file's bytes, so `sha256sum FILE` checks it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pf {

struct Config;

struct Provenance {
  std::string version;        // pathfollow version; empty: not recorded
  std::string command_line;   // as typed (arguments quoted where needed); empty: not recorded
  std::string controller;     // a classical controller's name; empty for a policy
  std::string settings_json;  // a JSON object: the controller's config section, key -> value
  std::string policy_file, policy_sha256, policy_selection;
  std::string path_file, path_sha256;  // empty: test tracks
  std::uint64_t first_seed = 0;
  int tracks = 0;
  std::string config_sha256;  // of ConfigToToml(cfg), i.e. of the config.toml saved beside the results

  bool empty() const { return controller.empty() && policy_file.empty(); }
};

// The provenance of evaluating `controller_name` (or, if policy_file is
// given, that policy) on `path_file` (empty: the config's test tracks).
// Reads the policy and path files to hash them; throws pf::Error if they
// cannot be read.
Provenance DescribeEvaluation(const Config& cfg, const std::string& controller_name, const std::string& policy_file,
                              const std::string& path_file);

// The "provenance" object of results.json (keys in a fixed order).
std::string ProvenanceJson(const Provenance& p);

// The "provenance" object of robustness.json: version and command line (as
// given), each policy file with its SHA-256, the conditions file with its
// SHA-256 (empty: the built-in grid), the test seeds and the SHA-256 of
// ConfigToToml(cfg). Throws pf::Error if a file cannot be read.
std::string RobustnessProvenanceJson(const Config& cfg, const std::vector<std::string>& policy_files,
                                     const std::string& conditions_file, const std::string& version,
                                     const std::string& command_line);

// argv as one line a shell would split back into the same arguments.
std::string QuotedCommandLine(int argc, const char* const* argv);

}  // namespace pf
