// Residual learning on a classical base (Silver et al. 2018, "Residual
// Policy Learning"; Johannink et al. 2019, "Residual Reinforcement Learning
// for Robot Control"; docs/training.md). With agent.residual_base set, the
// command sent to the car is
//     a = clip(a_base + scale * a_net, -1, 1)   (per component)
// where a_base is the base controller's action for the same input (its
// speed feed-forward keeps |dv| small, its model does most of the work) and
// a_net in [-1, 1]^2 the network's bounded correction, scale =
// (agent.residual_steer, agent.residual_accel). The network's input is the
// usual agent observation followed by a_base (2 numbers), so the critic,
// which sees that input and a_net, sees the combined action too; the
// exploration noise is added to a_net, so what the car explores is the
// combined action, and a shield around the policy sees the combined action
// it sends. The base is told the command actually sent (Controller::Sent),
// so that its dead-time compensation and its tracked actuator state
// predict through the combined commands.
//
// A policy file of a residual policy records the base's name, the scales
// and every setting of the base (its params struct, by the names of its
// range table), so the file alone drives the same car.
#pragma once

#include <memory>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "common/range_check.h"
#include "control/controller.h"
#include "control/mpc.h"
#include "control/pure_pursuit.h"
#include "control/stanley.h"

namespace pf {

// The [agent] settings of residual learning.
struct ResidualParams {
  // The base controller: "none" (the network alone, the paper's), "stanley",
  // "pure_pursuit" or "mpc"; its settings are the config's [stanley],
  // [pure_pursuit] or [mpc].
  std::string base = "none";
  double steer = 0.3;  // largest correction of the normalised steering command
  double accel = 0.5;  // largest correction of the normalised acceleration command
  // Share of training episodes whose base is told the true car's dead time
  // and lags instead of the nominal ones of [policy], so that the
  // correction also learns to leave a base with an exact model alone.
  double told_true = 0.0;

  bool active() const { return base != "none"; }

  // Each field's range ("agent.residual_<key>").
  static const RangeTable<ResidualParams>& Ranges();
  std::string Validate() const;
};

// What a residual policy carries: the scales, the base's name and settings.
struct ResidualSettings {
  ResidualParams params;
  StanleyParams stanley;
  PurePursuitParams pure_pursuit;
  MpcParams mpc;
};

// The settings as the policy file's "residual" object, and back (throws
// pf::Error naming `where` and the key on any problem: unknown keys, a
// missing or out-of-range setting).
nlohmann::ordered_json ResidualToJson(const ResidualSettings& s);
ResidualSettings ResidualFromJson(const nlohmann::json& j, const std::string& where);

// Every MPC setting as a JSON object (by the keys of its range tables), and
// back (each key present, in range; unknown keys refused; errors name `at`).
nlohmann::ordered_json MpcToJson(const MpcParams& p);
MpcParams MpcFromJson(const nlohmann::json& j, const std::string& at);

// The base controller of a residual policy and the combination rule, used
// alike by the trainer and by PolicyController (one code path).
class ResidualBase {
 public:
  explicit ResidualBase(const ResidualSettings& s);  // throws pf::Error if invalid

  const ResidualSettings& settings() const { return s_; }
  const Controller& controller() const { return *base_; }

  void Reset(const ControlInput& in) { base_->Reset(in); }
  // The base's action for this input (in [-1, 1]^2).
  Action Act(const ControlInput& in) { return base_->Act(in); }
  // clip(base + scale * correction, -1, 1), the correction clipped to [-1, 1] first.
  Action Combine(const Action& base, const Action& correction) const;
  // Tells the base the command sent after its last Act.
  void Sent(const Action& sent) { base_->Sent(sent); }

 private:
  ResidualSettings s_;
  std::unique_ptr<Controller> base_;
};

}  // namespace pf
