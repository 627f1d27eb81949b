#include "agent/learner_state.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "common/error.h"

namespace pf {

namespace {

// 2^50 updates lie centuries away; beyond, the count could overflow when incremented.
constexpr std::int64_t kMaxSteps = std::int64_t{1} << 50;

bool IsSecondMoment(const std::string& name) { return name.find("/exp_avg_sq/") != std::string::npos; }

}  // namespace

template <typename T>
void AddLearnerState(LearnerT<T>& learner, const std::string& prefix, SafetensorsBuilder* out) {
  for (const nn::TensorView<T>& t : learner.StateTensors()) out->View(prefix + t.name, t.shape, t.data);
  for (const NamedAdam<T>& o : learner.Optimizers()) {
    out->Values(prefix + o.name + "/step", std::vector<std::int64_t>{o.adam->step_count()});
    out->Values(prefix + o.name + "/lr", std::vector<double>{o.adam->params().lr});
  }
}

template <typename T>
void LoadLearnerState(const RawTensorFile& f, const std::string& prefix, LearnerT<T>* learner,
                      const std::string& where) {
  std::size_t expected = 0;  // tensors under prefix
  for (const nn::TensorView<T>& t : learner->StateTensors()) {
    const RawTensor& raw = ExpectTensor(f, prefix + t.name, DtypeOf<T>(), t.size, where);
    std::memcpy(t.data, raw.bytes.data(), raw.bytes.size());
    const bool second_moment = IsSecondMoment(t.name);
    for (std::size_t i = 0; i < t.size; ++i) {
      if (!std::isfinite(t.data[i])) throw Error(where + ": tensor '" + raw.name + "' holds a non-finite value");
      if (second_moment && t.data[i] < T(0)) throw Error(where + ": tensor '" + raw.name + "' is negative");
    }
    ++expected;
  }
  for (const NamedAdam<T>& o : learner->Optimizers()) {
    const std::string name = prefix + o.name;
    const auto steps = ExpectValues<std::int64_t>(f, name + "/step", 1, where)[0];
    const auto lr = ExpectValues<double>(f, name + "/lr", 1, where)[0];
    if (steps < 0 || steps > kMaxSteps) throw Error(where + ": tensor '" + name + "/step' lies outside [0, 2^50]");
    if (!std::isfinite(lr) || lr <= 0) throw Error(where + ": tensor '" + name + "/lr' is not a learning rate > 0");
    o.adam->set_step_count(steps);
    o.adam->set_lr(lr);
    expected += 2;
  }
  std::size_t found = 0;
  for (const RawTensor& t : f.tensors)
    if (t.name.compare(0, prefix.size(), prefix) == 0) ++found;
  if (found != expected)
    throw Error(where + ": " + std::to_string(found) + " tensors under '" + prefix + "', this learner has " +
                std::to_string(expected) + " (another algorithm or network?)");
}

template <typename T>
std::string LearnerStateBytes(LearnerT<T>& learner) {
  SafetensorsBuilder b;
  b.metadata()["format"] = "pathfollow-learner-state";
  AddLearnerState(learner, "", &b);
  return b.Encode();
}

template <typename T>
void LoadLearnerStateBytes(const std::string& bytes, LearnerT<T>* learner, const std::string& where) {
  const RawTensorFile f = ParseRawSafetensors(bytes, where + ": not a learner state", {true});
  if (f.metadata.count("format") == 0 || f.metadata.at("format") != "pathfollow-learner-state")
    throw Error(where + ": not a learner state (metadata 'format')");
  LoadLearnerState(f, "", learner, where);
}

template void AddLearnerState<float>(LearnerT<float>&, const std::string&, SafetensorsBuilder*);
template void AddLearnerState<double>(LearnerT<double>&, const std::string&, SafetensorsBuilder*);
template void LoadLearnerState<float>(const RawTensorFile&, const std::string&, LearnerT<float>*, const std::string&);
template void LoadLearnerState<double>(const RawTensorFile&, const std::string&, LearnerT<double>*,
                                       const std::string&);
template std::string LearnerStateBytes<float>(LearnerT<float>&);
template std::string LearnerStateBytes<double>(LearnerT<double>&);
template void LoadLearnerStateBytes<float>(const std::string&, LearnerT<float>*, const std::string&);
template void LoadLearnerStateBytes<double>(const std::string&, LearnerT<double>*, const std::string&);

}  // namespace pf
