// The learned policy as a Controller: the actor network (running BatchNorm
// statistics, no noise) behind the fixed observation scaling, loaded from a
// policy file (agent/policy_file.h). This is what `pathfollow eval --policy`
// drives, and what a C++ user deploys.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>

#include "agent/obs_scaling.h"
#include "agent/obs_stats.h"
#include "agent/policy_file.h"
#include "control/controller.h"
#include "nn/networks.h"
#include "nn/policy.h"
#include "sim/vehicle.h"

namespace pf {

// What a policy file records besides the weights.
struct PolicySettings {
  nn::ActorSettings actor;
  ObsScaling scaling;
  VehicleParams vehicle;  // the vehicle it was trained on
  int action_history = 0; // past actions in its input (env.action_history of its training)
  // What it saw in training (agent/obs_stats.h; metadata "obs_stats"), if
  // the file records it.
  std::optional<ObsStats> obs_stats;
};

// Packs an actor's tensors (parameters and BatchNorm buffers, e.g. from
// DdpgLearner::ActorTensors) and its settings into a policy file.
TensorFile ExportPolicy(const std::vector<nn::Tensor>& actor_tensors, const PolicySettings& settings,
                        const std::string& config_toml);

// Reads the settings from a policy file's metadata; throws pf::Error naming `where`.
PolicySettings PolicySettingsFrom(const TensorFile& f, const std::string& where);

class PolicyController : public Controller {
 public:
  // Loads and checks a policy file.
  explicit PolicyController(const std::string& policy_file);
  // From tensors in memory, e.g. during training.
  PolicyController(const std::vector<nn::Tensor>& actor_tensors, const PolicySettings& settings);

  std::string name() const override { return "ddpg"; }
  // Forgets the action history (a new episode).
  void Reset(const ControlInput&) override { history_.fill(0.0); }
  Action Act(const ControlInput& input) override;

  // The policy's action for a raw (unscaled) observation. A policy with an
  // action history remembers its own clipped actions since the last Reset,
  // exactly the history the environment appends in training.
  Action ActOnObservation(const Observation& obs);
  const PolicySettings& settings() const { return settings_; }

 private:
  PolicySettings settings_;
  std::unique_ptr<nn::Policy> policy_;
  AgentObservation obs_{};
  ActionHistory history_{};
};

}  // namespace pf
