// Fuzz harness: an OpenDRIVE map (`pathfollow path import ROAD.xodr`),
// through LoadOpenDrive and ImportOpenDrive of its first road's default lane
// with the speed cap, as the command does, then the environment and a
// controller driving the path: a map the importer accepts must give a valid
// path (or be refused with a pf::Error) that starts an episode with finite
// rewards and errors.
#include <cmath>
#include <cstdint>

#include "config/config.h"
#include "control/pure_pursuit.h"
#include "env/env.h"
#include "fuzz_support.h"
#include "track/opendrive.h"

namespace {

// As in fuzz_path_csv.cc: past the first waypoints, fast enough to fuzz.
constexpr int kStepsDriven = 200;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pf;
  static const Config cfg;
  static PathFollowEnv env = MakeEnv(cfg);
  static PurePursuitController controller(cfg.pure_pursuit);

  const std::string file = fuzz::WriteScratchFile("road.xodr", data, size);
  OdrMap map;
  if (!fuzz::Accepts([&] { map = LoadOpenDrive(file); })) return 0;
  OdrImportOptions o;
  o.max_lateral_accel = 3.0;
  o.max_long_accel = cfg.vehicle.max_accel;
  Path path;
  if (!fuzz::Accepts([&] { path = ImportOpenDrive(map, o); })) return 0;
  if (const std::string err = path.Validate(); !err.empty()) fuzz::Finding("an imported path is invalid: " + err);
  for (std::size_t i = 0; i < path.size(); ++i)
    if (!(path.v_ref[i] >= kMinVRef && path.v_ref[i] <= kMaxVRef))
      fuzz::Finding("v_ref out of range at waypoint " + std::to_string(i));
  if (!fuzz::Accepts([&] { env.Reset(path); })) return 0;
  controller.Reset(env.control_input());
  for (int i = 0; i < kStepsDriven; ++i) {
    const StepResult r = env.Step(controller.Act(env.control_input()));
    if (!std::isfinite(r.reward) || !std::isfinite(r.info.cte) || !std::isfinite(r.info.v_ref))
      fuzz::Finding("non-finite reward, cte or v_ref at step " + std::to_string(i));
    if (r.done()) break;
  }
  return 0;
}
