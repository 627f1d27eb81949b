// What an evaluation drove, written into its results.json ("provenance") so
// that a results file names its inputs: the controller and its settings, or
// the policy file with its SHA-256; the path file with its SHA-256, the
// folder of paths with each file's SHA-256, or the test seeds; the SHA-256
// of the resolved config.toml written beside it;
// the pathfollow version and the command line (filled in by the front end).
// Filled in from a Config by study/describe.h.
// Every hash is of the file's bytes, so `sha256sum FILE` checks it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pf {

struct Provenance {
  std::string version;        // pathfollow version; empty: not recorded
  std::string command_line;   // as typed (arguments quoted where needed); empty: not recorded
  std::string controller;     // a classical controller's name; empty for a policy
  std::string settings_json;  // a JSON object: the controller's config section, key -> value
  std::string policy_file, policy_sha256, policy_selection;
  std::string path_file, path_sha256;  // empty: test tracks (or a folder of paths)
  struct PathRecord {
    std::string file, sha256;
  };
  std::string paths_folder;             // a folder of paths (`--paths`); empty: none
  std::vector<PathRecord> paths;        // its files in the order driven
  std::uint64_t first_seed = 0;
  int tracks = 0;
  std::string config_sha256;  // of ConfigToToml(cfg), i.e. of the config.toml saved beside the results

  bool empty() const { return controller.empty() && policy_file.empty(); }
};

// The "provenance" object of results.json (keys in a fixed order).
std::string ProvenanceJson(const Provenance& p);

// argv as one line a shell would split back into the same arguments.
std::string QuotedCommandLine(int argc, const char* const* argv);

}  // namespace pf
