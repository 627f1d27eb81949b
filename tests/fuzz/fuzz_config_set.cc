// Fuzz harness: command-line overrides (`--set section.key=value`), one per
// line of the input, through ResolveConfig as the commands apply them; an
// accepted config must pass CheckResolvedConfig.
#include <cstdint>
#include <string>
#include <vector>

#include "config/config.h"
#include "fuzz_support.h"
#include "resolved_config_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pf;
  std::vector<std::string> overrides(1);
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == '\n')
      overrides.emplace_back();
    else
      overrides.back() += static_cast<char>(data[i]);
  }
  Config cfg;
  if (fuzz::Accepts([&] { cfg = ResolveConfig("", overrides); })) fuzz::CheckResolvedConfig(cfg);
  return 0;
}
