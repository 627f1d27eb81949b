// Every learning algorithm, one line each: the name agent.algorithm selects
// and how to build it.
#include <functional>

#include "agent/ddpg_learner.h"
#include "agent/learner.h"
#include "agent/sac_learner.h"
#include "agent/td3_learner.h"
#include "common/error.h"

namespace pf {

template class LearnerT<float>;
template class LearnerT<double>;

namespace {

struct LearnerEntry {
  const char* name;
  std::function<std::unique_ptr<Learner>(const LearnerParams&, const NetworkShape&, std::uint64_t)> make;
};

template <typename L>
std::unique_ptr<Learner> Make(const LearnerParams& p, const NetworkShape& s, std::uint64_t seed) {
  return std::make_unique<L>(p, s, seed);
}

const std::vector<LearnerEntry>& Registry() {
  static const std::vector<LearnerEntry> entries = {
      {"ddpg", Make<DdpgLearner>},
      {"td3", Make<Td3Learner>},
      {"sac", Make<SacLearner>},
  };
  return entries;
}

}  // namespace

std::unique_ptr<Learner> MakeLearner(const LearnerParams& params, const NetworkShape& shape, std::uint64_t seed) {
  for (const LearnerEntry& e : Registry())
    if (params.algorithm == e.name) return e.make(params, shape, seed);
  throw Error("agent.algorithm = \"" + params.algorithm + "\": must be one of " + LearnerNames());
}

bool IsLearnerName(const std::string& name) {
  for (const LearnerEntry& e : Registry())
    if (name == e.name) return true;
  return false;
}

std::string LearnerNames() {
  std::string out;
  for (const std::string& name : LearnerAlgorithms()) out += (out.empty() ? "\"" : ", \"") + name + "\"";
  return out;
}

std::vector<std::string> LearnerAlgorithms() {
  std::vector<std::string> out;
  for (const LearnerEntry& e : Registry()) out.push_back(e.name);
  return out;
}

}  // namespace pf
