// The controller registry: every classical controller is registered once,
// with its name, the config section that holds its settings, a line of help
// and a factory from the resolved config. The CLI, `compare`, `robustness`,
// the tuning tool and the Python module all read this one list, so adding a
// controller is its own file plus one line in controller_factory.cc.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "config/config.h"
#include "control/controller.h"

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

}  // namespace pf
