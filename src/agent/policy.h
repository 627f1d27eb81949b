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
#include "control/obs_stats.h"
#include "agent/policy_file.h"
#include "agent/residual.h"
#include "control/controller.h"
#include "control/delay_predictor.h"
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
  bool extend_lookahead = false;  // env.lookahead_past_end = "extend" in its training
  // What it saw in training (control/obs_stats.h; metadata "obs_stats"), if
  // the file records it.
  std::optional<ObsStats> obs_stats;
  // A residual policy's base and scales (agent/residual.h; metadata
  // settings "residual"); none: the network drives alone.
  std::optional<ResidualSettings> residual;
  // The learner that trained it (agent.algorithm: "ddpg", "td3", "sac"), the
  // policy's name in results: read from the training config the file
  // records (metadata "config", [agent] algorithm); "ddpg" for a file whose
  // config does not say (every learner before TD3 and SAC was DDPG). Not
  // written into "settings": the config already holds it.
  std::string algorithm = "ddpg";

  // The network's input size: the 77 observations, the action history and,
  // for a residual policy, the base's action.
  int input_size() const { return kObsSize + 2 * action_history + (residual ? 2 : 0); }
};

// Packs an actor's tensors (parameters and BatchNorm buffers, e.g. from
// DdpgLearner::ActorTensors) and its settings into a policy file.
TensorFile ExportPolicy(const std::vector<nn::Tensor>& actor_tensors, const PolicySettings& settings,
                        const std::string& config_toml);

// The value of [agent] algorithm in a training config's TOML text (a
// policy file's metadata "config"), "ddpg" if it has none; throws pf::Error
// naming `where` if the value is not a plain lower-case name.
std::string AlgorithmOfConfig(const std::string& config_toml, const std::string& where);

// Reads the settings from a policy file's metadata; throws pf::Error naming `where`.
PolicySettings PolicySettingsFrom(const TensorFile& f, const std::string& where);

// Throws pf::Error naming `where` and the tensor if a value is beyond the
// +-1e4 of any trained policy (the loader refuses such files).
void CheckPolicyValues(const std::vector<nn::Tensor>& tensors, const std::string& where);

// How a learned policy is deployed ([policy] settings).
struct PolicyParams {
  // [s] nominal dead time between the command and the wheels: the policy
  // acts on the observation of the state predicted, with the nominal model,
  // through the commands still on their way (0: off; docs/robustness.md).
  // A residual policy (agent/residual.h) acts on the observation as it was
  // trained to; this dead time is the one its base controller is told.
  double delay_compensation = 0.0;
  // [s] the nominal steering and acceleration lags a residual policy's MPC
  // base is told (its prediction model's, mpc.steer_lag / accel_lag); 0: none.
  double steer_lag = 0.0;
  double accel_lag = 0.0;

  // Each field's range ("policy.<key>").
  static const RangeTable<PolicyParams>& Ranges();
  // "" if every field is in its range, else "policy.<key> = <value>: <why>".
  std::string Validate() const;
};

// A residual policy's base settings told the deployment's nominal actuator:
// the dead time (Stanley, MPC) and the lags (MPC) of `p`. Pure pursuit has
// no compensation.
ResidualSettings TellActuator(ResidualSettings s, const PolicyParams& p);

class PolicyController : public Controller {
 public:
  // Loads and checks a policy file.
  explicit PolicyController(const std::string& policy_file, const PolicyParams& params = PolicyParams{});
  // From tensors in memory, e.g. during training.
  PolicyController(const std::vector<nn::Tensor>& actor_tensors, const PolicySettings& settings,
                   const PolicyParams& params = PolicyParams{});

  // The algorithm that trained it (PolicySettings::algorithm).
  std::string name() const override { return settings_.algorithm; }
  // The policy file this was loaded from (empty: built from tensors).
  const std::string& file() const { return file_; }
  // Forgets the action history and the pending commands (a new episode).
  void Reset(const ControlInput& input) override;
  Action Act(const ControlInput& input) override;

  // The policy's action for a raw (unscaled) observation. A policy with an
  // action history remembers its own clipped actions since the last Reset,
  // exactly the history the environment appends in training. A residual
  // policy needs its base's action for the same input: `base` (ignored
  // otherwise), and returns the combined action.
  Action ActOnObservation(const Observation& obs, const Action& base = Action{0.0, 0.0});
  // The same for an observation that brings its own action history
  // (2 * settings().action_history numbers, newest first, as the
  // environment appends them after the 77): the policy's remembered
  // history, base action and correction are neither read nor changed, so
  // calls on unrelated observations (a batch) are independent.
  Action ActOnAgentObservation(const Observation& obs, const double* history, const Action& base = Action{0.0, 0.0});
  const PolicySettings& settings() const { return settings_; }
  // The raw observation the last Act acted on: the input's, or with delay
  // compensation the one of the predicted state.
  const Observation& acted_on() const { return *acted_on_; }
  const Observation* acted_on_observation() const override { return acted_on_; }
  // A residual policy: its base's action in the last Act (what the network
  // saw besides the observation) and the network's correction.
  const Action& base_action() const { return base_action_; }
  const Action& correction() const { return correction_; }

 private:
  Action ActOnInput(const ControlInput& input, const Action& base);
  // The network (and a residual policy's combination) on obs and history;
  // a residual policy's correction goes to *correction.
  Action Forward(const Observation& obs, const double* history, const Action& base, Action* correction);

  PolicySettings settings_;
  PolicyParams params_;
  std::string file_;
  std::unique_ptr<nn::Policy> policy_;
  DelayPredictor predictor_;
  Observation own_obs_{};
  const Observation* acted_on_ = &own_obs_;
  AgentObservation obs_{};
  ActionHistory history_{};
  std::unique_ptr<ResidualBase> base_;  // a residual policy's base
  Action base_action_{0.0, 0.0};
  Action correction_{0.0, 0.0};
};

}  // namespace pf
