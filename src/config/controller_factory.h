// Builds a Controller by name from the resolved config, so every front end
// (CLI, benchmarks, Python) offers the same controllers with the same settings.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "config/config.h"
#include "control/controller.h"

namespace pf {

// Names accepted by MakeController.
std::vector<std::string> ControllerNames();

// Throws pf::Error for an unknown name (listing the known ones).
std::unique_ptr<Controller> MakeController(const std::string& name, const Config& cfg);

}  // namespace pf
