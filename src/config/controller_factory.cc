#include "config/controller_factory.h"

#include <algorithm>
#include <utility>

#include "agent/adaptive_mpc.h"
#include "agent/policy.h"
#include "common/error.h"
#include "common/suggest.h"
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
  const std::string near = DidYouMean(name, ControllerNames());
  throw Error("unknown controller '" + name + "'" + (near.empty() ? " (known: " + ControllerNameList() + ")" : near));
}


Range ControllerNameRange() {
  return Range::Registered(IsControllerName, ControllerNameList).Note("a registered controller");
}

std::string ShieldControllersRegistered(const ShieldParams& shield) {
  for (const std::string& err : {ControllerNameRange().Check("shield.fallback", shield.fallback),
                                 ControllerNameRange().Check("shield.predict_with", shield.predict_with)})
    if (!err.empty()) return err;
  return {};
}

ShieldMonitor MakeShieldMonitor(const Config& cfg, std::optional<ObsStats> stats) {
  if (const std::string err = cfg.shield.Validate(); !err.empty()) throw Error(err);
  if (const std::string err = ShieldControllersRegistered(cfg.shield); !err.empty()) throw Error(err);
  return ShieldMonitor(cfg.shield, std::move(stats), MakeController(cfg.shield.predict_with, cfg));
}

std::unique_ptr<Controller> MakeShielded(std::unique_ptr<Controller> primary, const Config& cfg,
                                         std::optional<ObsStats> stats) {
  ShieldMonitor monitor = MakeShieldMonitor(cfg, std::move(stats));
  return std::make_unique<ShieldController>(std::move(primary), MakeController(cfg.shield.fallback, cfg),
                                            std::move(monitor));
}

std::unique_ptr<Controller> MakeShieldedPolicy(const std::string& policy_file, const Config& cfg) {
  std::unique_ptr<Controller> learned = LoadLearnedController(policy_file, cfg.policy);
  std::optional<ObsStats> stats;
  if (const auto* policy = dynamic_cast<const PolicyController*>(learned.get())) stats = policy->settings().obs_stats;
  return MakeShielded(std::move(learned), cfg, std::move(stats));
}

}  // namespace pf
