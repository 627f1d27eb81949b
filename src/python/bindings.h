// The Python module pathfollow._core (docs/python.md): thin bindings over the
// core library. Each Bind* function adds one concern's classes and functions;
// the Python package (src/python/pathfollow) builds the Gymnasium API on them.
#pragma once

#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "config/config.h"

namespace pf::python {

namespace py = pybind11;

// The resolved config of (optional) file and "section.key=value" overrides,
// checked as the CLI checks --config and --set.
inline Config ResolveFromPython(const std::string& config_file, const std::vector<std::string>& overrides) {
  return ResolveConfig(config_file, overrides);
}

void BindEnv(py::module_& m);
void BindControl(py::module_& m);
void BindTrain(py::module_& m);
void BindCli(py::module_& m);
void BindPolicyFile(py::module_& m);

}  // namespace pf::python
