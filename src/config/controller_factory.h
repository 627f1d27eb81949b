// The controller registry: every classical controller is registered once,
// with its name, the config section that holds its settings, a line of help
// and a factory from the resolved config. The CLI, `compare`, `robustness`,
// the tuning tool and the Python module all read this one list, so adding a
// controller is its own file plus one line in controller_factory.cc.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "config/config.h"
#include "control/controller.h"
#include "control/obs_stats.h"
#include "control/shield.h"

namespace pf {

struct ControllerEntry {
  std::string name;     // e.g. "stanley"
  std::string section;  // its settings' config section
  std::string help;     // one line for --help
  std::function<std::unique_ptr<Controller>(const Config&)> make;
};

const std::vector<ControllerEntry>& ControllerRegistry();

// Names of the registered controllers, in registry order.
std::vector<std::string> ControllerNames();
// Whether `name` is registered, and all names ("pure_pursuit, stanley, mpc").
bool IsControllerName(const std::string& name);
std::string ControllerNameList();

// Throws pf::Error for an unknown name (listing the known ones).
std::unique_ptr<Controller> MakeController(const std::string& name, const Config& cfg);

// The monitor of cfg.shield, its prediction driven by cfg.shield.predict_with
// from the registry.
ShieldMonitor MakeShieldMonitor(const Config& cfg, std::optional<ObsStats> stats);

// `primary` under a shield configured by cfg.shield, with cfg.shield.fallback
// built from the registry; `stats` are the primary policy's training
// statistics, if any. Throws pf::Error for an unknown fallback.
std::unique_ptr<Controller> MakeShielded(std::unique_ptr<Controller> primary, const Config& cfg,
                                         std::optional<ObsStats> stats);

// A policy file (agent/policy.h) under the shield, with the observation
// statistics the file holds (if any).
std::unique_ptr<Controller> MakeShieldedPolicy(const std::string& policy_file, const Config& cfg);

// The range of a setting that names a controller: the registered names.
// The shield's two such settings (shield.fallback, shield.predict_with) get
// it here, where the registry is, not in control/shield.h.
Range ControllerNameRange();

// Empty if shield.fallback and shield.predict_with name registered
// controllers; otherwise the message saying which does not.
std::string ShieldControllersRegistered(const ShieldParams& shield);

}  // namespace pf
