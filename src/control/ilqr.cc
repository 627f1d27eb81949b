#include "control/ilqr.h"

#include <cstdio>

namespace pf {

const char* MpcTerminationName(MpcTermination t) {
  switch (t) {
    case MpcTermination::kConverged: return "converged";
    case MpcTermination::kIterationLimit: return "iteration limit";
    case MpcTermination::kLineSearchFailed: return "line search failed";
    case MpcTermination::kRegularisationLimit: return "regularisation limit";
  }
  return "unknown";
}

std::string MpcStats::message() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s after %d iterations: cost %.6g -> %.6g in %.3f ms", MpcTerminationName(termination),
                iterations, initial_cost, cost, solve_seconds * 1e3);
  return buf;
}

}  // namespace pf
