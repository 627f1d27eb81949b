// Fuzz harness: a user's path CSV (`pathfollow eval --path FILE.csv`),
// through LoadPathCsv and then the environment and a controller driving it,
// as the eval does: a path the loader accepts must start an episode (or be
// refused by Reset with a pf::Error) and give finite rewards and errors.
#include <cmath>
#include <cstdint>
#include <memory>

#include "config/config.h"
#include "control/pure_pursuit.h"
#include "env/env.h"
#include "fuzz_support.h"
#include "track/path.h"

namespace {

// Steps driven on an accepted path: enough to pass the first waypoints and
// the start-up of every term of the reward, few enough for fuzzing speed.
constexpr int kStepsDriven = 200;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pf;
  static const Config cfg;
  static PathFollowEnv env = MakeEnv(cfg);
  static PurePursuitController controller(cfg.pure_pursuit);

  const std::string file = fuzz::WriteScratchFile("path.csv", data, size);
  Path path;
  if (!fuzz::Accepts([&] { path = LoadPathCsv(file); })) return 0;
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
