// What the config harnesses check on a config the loader accepted: it is
// valid, its resolved TOML (what every run writes beside its results) reads
// back to the same config, and the environment and every registered
// controller can be built from it.
#pragma once

#include <string>

#include "config/config.h"
#include "config/controller_factory.h"
#include "fuzz_support.h"

namespace pf::fuzz {

inline void CheckResolvedConfig(const Config& cfg) {
  if (const std::string err = cfg.Validate(); !err.empty()) Finding("an accepted config does not validate: " + err);
  const std::string toml = ConfigToToml(cfg);
  const std::string file = WriteScratchFile("resolved.toml", toml);
  Config again;
  if (!Accepts([&] { again = ResolveConfig(file, {}); }))
    Finding("the resolved TOML of an accepted config does not load back");
  if (ConfigToToml(again) != toml) Finding("the resolved TOML of an accepted config reads back differently");
  // Constructors may still refuse a combination of settings (pf::Error), but
  // must not crash.
  Accepts([&] { MakeEnv(cfg); });
  for (const std::string& name : ControllerNames()) Accepts([&] { MakeController(name, cfg); });
}

}  // namespace pf::fuzz
