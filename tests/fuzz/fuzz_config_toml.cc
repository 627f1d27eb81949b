// Fuzz harness: a TOML config file (`--config FILE`, a run's config.toml),
// through ResolveConfig as every command loads it; an accepted config must
// pass CheckResolvedConfig.
#include <cstdint>

#include "config/config.h"
#include "fuzz_support.h"
#include "resolved_config_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pf;
  const std::string file = fuzz::WriteScratchFile("config.toml", data, size);
  Config cfg;
  if (fuzz::Accepts([&] { cfg = ResolveConfig(file, {}); })) fuzz::CheckResolvedConfig(cfg);
  return 0;
}
