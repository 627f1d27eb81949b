#include "agent/learner_state.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <istream>
#include <ostream>

#include "common/error.h"

namespace pf {

namespace {

template <typename V>
void Put(std::ostream& out, V v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(v));
}

template <typename V>
V Get(std::istream& in, const std::string& what) {
  V v{};
  in.read(reinterpret_cast<char*>(&v), sizeof(v));
  if (!in) throw Error(what + ": truncated learner state");
  return v;
}

std::vector<int> ShapeFields(const NetworkShape& s) {
  return {s.obs_dim, s.actor_hidden, s.actor_head_hidden, s.critic_hidden, s.batch_norm ? 1 : 0};
}

}  // namespace

template <typename T>
void SaveLearnerState(std::ostream& out, const char (&magic)[9], const NetworkShape& shape,
                      const std::vector<nn::TensorView<T>>& tensors, const std::vector<const nn::Adam<T>*>& adams) {
  out.write(magic, 8);
  Put<std::uint32_t>(out, sizeof(T));
  for (int v : ShapeFields(shape)) Put<std::int32_t>(out, v);
  Put<std::uint32_t>(out, static_cast<std::uint32_t>(tensors.size()));
  for (const auto& t : tensors) {
    Put<std::uint32_t>(out, static_cast<std::uint32_t>(t.name.size()));
    out.write(t.name.data(), static_cast<std::streamsize>(t.name.size()));
    Put<std::uint64_t>(out, t.size);
    out.write(reinterpret_cast<const char*>(t.data), static_cast<std::streamsize>(sizeof(T) * t.size));
  }
  for (const nn::Adam<T>* adam : adams) {
    Put<std::int64_t>(out, adam->step_count());
    Put<double>(out, adam->params().lr);
  }
  if (!out) throw Error("writing the learner state failed");
}

template <typename T>
void LoadLearnerState(std::istream& in, const char (&magic)[9], const NetworkShape& shape,
                      const std::vector<nn::TensorView<T>>& tensors, const std::vector<nn::Adam<T>*>& adams,
                      const std::string& what) {
  char m[8];
  in.read(m, 8);
  if (!in || std::memcmp(m, magic, 8) != 0) throw Error(what + ": not a " + std::string(magic, 8) + " learner state");
  if (Get<std::uint32_t>(in, what) != sizeof(T)) throw Error(what + ": learner state has another number type");
  for (int v : ShapeFields(shape))
    if (Get<std::int32_t>(in, what) != v)
      throw Error(what + ": learner state was made with another network shape (obs_dim / widths / batch_norm)");
  if (Get<std::uint32_t>(in, what) != tensors.size()) throw Error(what + ": learner state has another tensor count");
  std::string name;
  for (const auto& t : tensors) {
    const auto len = Get<std::uint32_t>(in, what);
    if (len != t.name.size()) throw Error(what + ": learner state: expected tensor " + t.name);
    name.resize(len);
    in.read(name.data(), len);
    if (!in || name != t.name) throw Error(what + ": learner state: expected tensor " + t.name);
    if (Get<std::uint64_t>(in, what) != t.size) throw Error(what + ": learner state: " + t.name + " has another size");
    in.read(reinterpret_cast<char*>(t.data), static_cast<std::streamsize>(sizeof(T) * t.size));
    if (!in) throw Error(what + ": truncated learner state");
    const bool second_moment = t.name.find("/exp_avg_sq/") != std::string::npos;
    for (std::size_t i = 0; i < t.size; ++i) {
      if (!std::isfinite(t.data[i])) throw Error(what + ": learner state: " + t.name + " holds a non-finite value");
      if (second_moment && t.data[i] < T(0)) throw Error(what + ": learner state: " + t.name + " is negative");
    }
  }
  for (nn::Adam<T>* adam : adams) {
    const auto steps = Get<std::int64_t>(in, what);
    const auto lr = Get<double>(in, what);
    if (steps < 0) throw Error(what + ": learner state has a negative Adam step count");
    if (!std::isfinite(lr) || lr <= 0) throw Error(what + ": learner state has an Adam learning rate that is not > 0");
    adam->set_step_count(steps);
    adam->set_lr(lr);
  }
}

template void SaveLearnerState<float>(std::ostream&, const char (&)[9], const NetworkShape&,
                                      const std::vector<nn::TensorView<float>>&,
                                      const std::vector<const nn::Adam<float>*>&);
template void SaveLearnerState<double>(std::ostream&, const char (&)[9], const NetworkShape&,
                                       const std::vector<nn::TensorView<double>>&,
                                       const std::vector<const nn::Adam<double>*>&);
template void LoadLearnerState<float>(std::istream&, const char (&)[9], const NetworkShape&,
                                      const std::vector<nn::TensorView<float>>&, const std::vector<nn::Adam<float>*>&,
                                      const std::string&);
template void LoadLearnerState<double>(std::istream&, const char (&)[9], const NetworkShape&,
                                       const std::vector<nn::TensorView<double>>&,
                                       const std::vector<nn::Adam<double>*>&, const std::string&);

}  // namespace pf
