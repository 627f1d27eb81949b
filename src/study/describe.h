// The provenance (eval/provenance.h) of an evaluation or a robustness study,
// worked out from the resolved config and the files it reads.
#pragma once

#include <string>
#include <vector>

#include "config/config.h"
#include "eval/provenance.h"
#include "track/path_folder.h"

namespace pf {

// The provenance of evaluating `controller_name` (or, if policy_file is
// given, that policy) on `path_file` (empty: the config's test tracks).
// Reads the policy and path files to hash them; throws pf::Error if they
// cannot be read.
Provenance DescribeEvaluation(const Config& cfg, const std::string& controller_name, const std::string& policy_file,
                              const std::string& path_file);

// Records in *p that the evaluation drove the paths of folder `folder`
// (track/path_folder.h) instead of the test tracks: each file with its
// SHA-256, in order. Throws pf::Error if a file cannot be read.
void DescribePathFolder(const std::string& folder, const std::vector<NamedPath>& paths, Provenance* p);

// The "provenance" object of robustness.json: version and command line (as
// given), each policy file with its SHA-256, the conditions file with its
// SHA-256 (empty: the built-in grid), the test seeds (or, if `paths` is not
// empty, the folder and each path file with its SHA-256) and the SHA-256 of
// ConfigToToml(cfg). Throws pf::Error if a file cannot be read.
std::string RobustnessProvenanceJson(const Config& cfg, const std::vector<std::string>& policy_files,
                                     const std::string& conditions_file, const std::string& version,
                                     const std::string& command_line, const std::string& paths_folder = "",
                                     const std::vector<NamedPath>& paths = {});

}  // namespace pf
