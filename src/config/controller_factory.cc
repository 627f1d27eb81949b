#include "config/controller_factory.h"

#include "common/error.h"
#include "control/mpc.h"
#include "control/pure_pursuit.h"
#include "control/stanley.h"

namespace pf {

std::vector<std::string> ControllerNames() { return {"pure_pursuit", "stanley", "mpc"}; }

std::unique_ptr<Controller> MakeController(const std::string& name, const Config& cfg) {
  if (name == "pure_pursuit") return std::make_unique<PurePursuitController>(cfg.pure_pursuit);
  if (name == "stanley") return std::make_unique<StanleyController>(cfg.stanley);
  if (name == "mpc") return std::make_unique<MpcController>(cfg.mpc);
  std::string known;
  for (const std::string& n : ControllerNames()) known += (known.empty() ? "" : ", ") + n;
  throw Error("unknown controller '" + name + "' (known: " + known + ")");
}

}  // namespace pf
