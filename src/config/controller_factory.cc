#include "config/controller_factory.h"

#include "common/error.h"
#include "control/pure_pursuit.h"

namespace pf {

std::vector<std::string> ControllerNames() { return {"pure_pursuit"}; }

std::unique_ptr<Controller> MakeController(const std::string& name, const Config& cfg) {
  if (name == "pure_pursuit") return std::make_unique<PurePursuitController>(cfg.pure_pursuit);
  std::string known;
  for (const std::string& n : ControllerNames()) known += (known.empty() ? "" : ", ") + n;
  throw Error("unknown controller '" + name + "' (known: " + known + ")");
}

}  // namespace pf
