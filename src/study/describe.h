// The provenance (eval/provenance.h) of an evaluation or a robustness study,
// worked out from the resolved config and the files it reads.
#pragma once

#include <string>
#include <vector>

#include "config/config.h"
#include "eval/provenance.h"

namespace pf {

// The provenance of evaluating `controller_name` (or, if policy_file is
// given, that policy) on `path_file` (empty: the config's test tracks).
// Reads the policy and path files to hash them; throws pf::Error if they
// cannot be read.
Provenance DescribeEvaluation(const Config& cfg, const std::string& controller_name, const std::string& policy_file,
                              const std::string& path_file);

// The "provenance" object of robustness.json: version and command line (as
// given), each policy file with its SHA-256, the conditions file with its
// SHA-256 (empty: the built-in grid), the test seeds and the SHA-256 of
// ConfigToToml(cfg). Throws pf::Error if a file cannot be read.
std::string RobustnessProvenanceJson(const Config& cfg, const std::vector<std::string>& policy_files,
                                     const std::string& conditions_file, const std::string& version,
                                     const std::string& command_line);

}  // namespace pf
