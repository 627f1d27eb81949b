// _core.save_policy and _core.obs_scaling: a policy file for an actor
// trained in Python (e.g. with PyTorch), written by the trainer's own writer
// (agent/policy.h ExportPolicy, agent/policy_file.h SaveTensorFile: atomic)
// with the settings the trainer records for the same config
// (train/policy_settings.h), so that every C++ command can drive it.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "agent/policy.h"
#include "agent/policy_file.h"
#include "bindings.h"
#include "common/error.h"
#include "env_handle.h"
#include "nn/policy.h"
#include "train/policy_settings.h"

namespace pf::python {

namespace {

void SavePolicy(const std::string& file, const std::vector<std::string>& names, const std::vector<py::array>& arrays,
                const std::string& config_file, const std::vector<std::string>& overrides) {
  const std::string what = "save_policy";
  if (names.size() != arrays.size()) throw Error(what + ": one array per tensor name");
  const Config cfg = ResolveFromPython(config_file, overrides);
  std::vector<nn::Tensor> tensors;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const py::array_t<float, py::array::c_style | py::array::forcecast> a(arrays[i]);
    nn::Tensor t;
    t.name = names[i];
    for (py::ssize_t d = 0; d < a.ndim(); ++d) t.shape.push_back(static_cast<std::int64_t>(a.shape(d)));
    t.data.assign(a.data(), a.data() + a.size());
    for (std::size_t k = 0; k < t.data.size(); ++k)
      if (!std::isfinite(t.data[k]))
        throw Error(what + ": tensor '" + t.name + "' holds a NaN or an infinity at index " + std::to_string(k));
    for (const nn::Tensor& other : tensors)
      if (other.name == t.name) throw Error(what + ": tensor '" + t.name + "' given twice");
    tensors.push_back(std::move(t));
  }
  nn::ActorSettings actor;
  try {
    actor = nn::InferActorSettings(tensors);
  } catch (const Error& e) {
    throw Error(what + ": " + e.what() + " (the actor's layout: docs/python.md, \"Saving a policy\")");
  }
  const PolicySettings settings = PolicySettingsOf(cfg, actor);
  if (actor.obs_dim != settings.input_size())
    throw Error(what + ": fc1.weight has " + std::to_string(actor.obs_dim) + " inputs, but the config's agent input is " +
                std::to_string(settings.input_size()) + " (" + std::to_string(kObsSize) + " observations" +
                (settings.action_history ? ", an action history of " + std::to_string(settings.action_history) : "") +
                (settings.residual ? ", the base's action" : "") + ")");
  if (const std::string err = actor.Validate("actor."); !err.empty()) throw Error(what + ": " + err);
  CheckPolicyValues(tensors, what);
  // The runtime's own check of names and shapes (every tensor of the layout,
  // none other), and its order of the tensors: parameters, then buffers.
  std::vector<nn::Tensor> ordered;
  try {
    ordered = nn::Policy(tensors).Tensors();
  } catch (const Error& e) {
    throw Error(what + ": " + e.what());
  }
  SaveTensorFile(ExportPolicy(ordered, settings, ConfigToToml(cfg)), file);
}

}  // namespace

void BindPolicyFile(py::module_& m) {
  m.def("save_policy", &SavePolicy, py::arg("file"), py::arg("names"), py::arg("arrays"), py::arg("config_file"),
        py::arg("overrides"));
  m.def(
      "obs_scaling",
      [](const std::string& config_file, const std::vector<std::string>& overrides) {
        const ObsScaling s = ObsScalingOf(ResolveFromPython(config_file, overrides));
        Observation ones;
        ones.fill(1.0);
        float scaled[kObsSize];
        s.Apply(ones, scaled);
        return py::array_t<float>(kObsSize, scaled);
      },
      py::arg("config_file"), py::arg("overrides"));
}

}  // namespace pf::python
