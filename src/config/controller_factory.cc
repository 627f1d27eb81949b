#include "config/controller_factory.h"

#include "common/error.h"
#include "control/mpc.h"
#include "control/pure_pursuit.h"
#include "control/stanley.h"

namespace pf {

const std::vector<ControllerEntry>& ControllerRegistry() {
  static const std::vector<ControllerEntry> registry = {
      {"pure_pursuit", "pure_pursuit", "geometric pure pursuit with the shared speed controller",
       [](const Config& c) { return std::make_unique<PurePursuitController>(c.pure_pursuit); }},
      {"stanley", "stanley", "Stanley steering with curvature feed-forward and the shared speed controller",
       [](const Config& c) { return std::make_unique<StanleyController>(c.stanley); }},
      {"mpc", "mpc", "nonlinear MPC (iLQR) on the nominal kinematic model",
       [](const Config& c) { return std::make_unique<MpcController>(c.mpc); }},
  };
  return registry;
}

std::vector<std::string> ControllerNames() {
  std::vector<std::string> names;
  for (const ControllerEntry& e : ControllerRegistry()) names.push_back(e.name);
  return names;
}

bool IsControllerName(const std::string& name) {
  for (const ControllerEntry& e : ControllerRegistry())
    if (e.name == name) return true;
  return false;
}

std::string ControllerNameList() {
  std::string known;
  for (const std::string& n : ControllerNames()) known += (known.empty() ? "" : ", ") + n;
  return known;
}

std::unique_ptr<Controller> MakeController(const std::string& name, const Config& cfg) {
  for (const ControllerEntry& e : ControllerRegistry())
    if (e.name == name) return e.make(cfg);
  throw Error("unknown controller '" + name + "' (known: " + ControllerNameList() + ")");
}

}  // namespace pf
