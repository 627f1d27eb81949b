// Links only pathfollow::policy: loads a policy file and prints its action
// on a straight road.
#include <cstdio>

#include "agent/policy.h"
#include "common/error.h"
#include "straight_road.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: deploy POLICY.safetensors\n");
    return 2;
  }
  try {
    pf::PolicyController policy(argv[1]);
    const pf::Action a = policy.ActOnObservation(StraightRoadObservation());
    std::printf("%.9g %.9g\n", a[0], a[1]);
  } catch (const pf::Error& e) {
    std::fprintf(stderr, "deploy: %s\n", e.what());
    return 1;
  }
  return 0;
}
