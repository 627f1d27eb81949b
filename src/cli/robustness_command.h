// `pathfollow robustness`: the options and the run, apart from the parser.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pf::cli {

struct RobustnessOptions {
  std::vector<std::string> policies;   // policy files to drive beside the controllers
  std::string conditions_file;         // empty: the built-in grid
  int tracks = 10;
  std::uint64_t first_seed = 1'000'000'000'000ULL;
  std::string out = "runs/robustness";
  std::string config_file;
  std::vector<std::string> overrides;
  int threads = 2;
};

int RunRobustnessCommand(const RobustnessOptions& o);

}  // namespace pf::cli
