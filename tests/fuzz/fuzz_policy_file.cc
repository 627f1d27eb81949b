// Fuzz harness: a policy file (`pathfollow eval --policy FILE`, the report,
// a deployed PolicyController), through the PolicyController constructor
// that every front end loads policies with. A policy it accepts must give
// finite actions on the first observation of a test track, or refuse the
// step with a pf::Error (a network that overflows float32 despite the
// magnitude bound of the loader).
#include <cmath>
#include <cstdint>

#include "agent/policy.h"
#include "config/config.h"
#include "env/env.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pf;
  static const Observation first_observation = [] {
    PathFollowEnv env = MakeEnv(Config{});
    env.Reset(Config{}.eval.first_seed);
    return env.observation();
  }();

  const std::string file = fuzz::WriteScratchFile("policy.safetensors", data, size);
  std::unique_ptr<PolicyController> policy;
  if (!fuzz::Accepts([&] { policy = std::make_unique<PolicyController>(file); })) return 0;
  for (int step = 0; step < 3; ++step) {  // 3: the action history, if any, fills too
    Action a{0.0, 0.0};
    if (!fuzz::Accepts([&] { a = policy->ActOnObservation(first_observation); })) return 0;
    if (!std::isfinite(a[0]) || !std::isfinite(a[1])) fuzz::Finding("an accepted policy gives a non-finite action");
  }
  return 0;
}
