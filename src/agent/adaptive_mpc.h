// A learned actuator estimator in front of the actuator-aware MPC: the MPC
// is told the nominal actuator, and a network estimates, from the last
// commands it sent and the car's measured response, the true car's dead
// time and steering lag; the MPC plans with that estimate from step to step
// (MpcController::Retell). The idea is Rapid Motor Adaptation's (Kumar et
// al. 2021, "RMA: Rapid Motor Adaptation for Legged Robots"): a base
// controller that is excellent when it knows the environment's hidden
// factors (here the MPC told the true actuator, the oracle of the mismatch
// study), and an adaptation module, learned in simulation where the factors
// are known, that infers them online from the state-action history.
// docs/robustness.md, "A learned actuator estimator".
//
// The estimator's input, oldest step first over `window` steps: the
// steering command sent (normalised), the measured steering angle /
// max_steer, the acceleration command sent (normalised) and the measured
// acceleration (speed difference / dt) / max_accel; zeros before the
// episode's first step. Its output, the actor network of nn/ (tanh heads, no
// BatchNorm), maps [-1, 1] to [0, max_delay] s and [0, max_steer_lag] s.
//
// The file (safetensors, like a policy file) holds the network and in its
// metadata "format": "pathfollow-adaptive-mpc", "settings" (the estimator's
// settings and every MPC setting) and "config" (the training run's TOML).
// `pathfollow eval --policy FILE` drives it (LoadLearnedController).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "agent/policy.h"
#include "control/controller.h"
#include "control/mpc.h"
#include "nn/policy.h"

namespace pf {

struct EstimatorSettings {
  int window = 16;             // past steps in the input
  double max_delay = 0.5;      // [s] the largest dead time it can estimate (and the MPC remembers commands for)
  double max_steer_lag = 0.6;  // [s] the largest steering lag it can estimate
  // Steps of an episode before the estimate replaces the told values (the
  // window holds only zeros before the first step).
  int warmup = 8;
  int inputs() const { return 4 * window; }
};

// The window of commands and measurements, newest last.
class ActuatorHistory {
 public:
  explicit ActuatorHistory(int window = 16) : window_(window), rows_(static_cast<std::size_t>(4 * window), 0.0f) {}
  // A new episode: no commands yet, `est` the first measurement.
  void Reset(const VehicleState& est);
  // The command sent in the last step and the measurement after it.
  void Push(const Action& sent, const VehicleState& est, const VehicleParams& vp);
  const float* data() const { return rows_.data(); }
  int size() const { return 4 * window_; }

 private:
  int window_;
  std::vector<float> rows_;  // 4 numbers per step, oldest first
  VehicleState last_{};
};

class ActuatorEstimator {
 public:
  ActuatorEstimator(const std::vector<nn::Tensor>& tensors, const EstimatorSettings& s);
  // (dead time [s], steering lag [s]) for a window of ActuatorHistory.
  std::array<double, 2> Estimate(const float* window) const;
  const EstimatorSettings& settings() const { return s_; }

 private:
  EstimatorSettings s_;
  std::unique_ptr<nn::Policy> net_;
};

// Normalised estimator targets in [-1, 1] from true values, and back.
std::array<double, 2> EstimatorTargets(const EstimatorSettings& s, double delay, double steer_lag);
std::array<double, 2> EstimatorValues(const EstimatorSettings& s, const float* out);

class AdaptiveMpcController : public Controller {
 public:
  // `told`: the nominal actuator (policy.delay_compensation, steer_lag,
  // accel_lag); the acceleration lag stays the told one, the dead time and
  // the steering lag are estimated. Without an estimator (nullptr) it keeps
  // the told values: the MPC told the nominal, used to collect training data.
  AdaptiveMpcController(const MpcParams& mpc, const EstimatorSettings& s,
                        std::shared_ptr<const ActuatorEstimator> estimator, const PolicyParams& told);

  std::string name() const override { return "mpc+estimator"; }
  void Reset(const ControlInput& input) override;
  Action Act(const ControlInput& input) override;
  void Sent(const Action& sent) override;

  // The estimate the last Act planned with: dead time, steering lag [s].
  const std::array<double, 2>& estimate() const { return estimate_; }
  const ActuatorHistory& history() const { return history_; }

 private:
  MpcController mpc_;
  EstimatorSettings s_;
  std::shared_ptr<const ActuatorEstimator> estimator_;
  PolicyParams told_;
  ActuatorHistory history_;
  Action last_sent_{0.0, 0.0};
  std::array<double, 2> estimate_{0.0, 0.0};
  std::array<double, 2> sum_{0.0, 0.0};  // of the network's estimates this episode
  int count_ = 0;
  int steps_ = 0;  // Acts since the last Reset, this one included
};

// A learned controller from its file: a policy file (PolicyController) or
// an adaptive MPC's (AdaptiveMpcController), by the file's "format".
// Throws pf::Error naming the file.
std::unique_ptr<Controller> LoadLearnedController(const std::string& file, const PolicyParams& params = {});

// Writes / reads an adaptive MPC's file.
TensorFile ExportAdaptiveMpc(const std::vector<nn::Tensor>& net, const EstimatorSettings& s, const MpcParams& mpc,
                             const std::string& config_toml);
struct AdaptiveMpcFile {
  EstimatorSettings estimator;
  MpcParams mpc;
  std::shared_ptr<const ActuatorEstimator> net;
};
AdaptiveMpcFile ReadAdaptiveMpc(const TensorFile& f, const std::string& where);

// The MPC settings an adaptive MPC drives with: `mpc` with the lag model on
// (the estimate is a lag) and the commands of max_delay remembered. Throws
// pf::Error for another prediction model than "kinematic".
MpcParams AdaptiveMpcParams(MpcParams mpc, const EstimatorSettings& s);

}  // namespace pf
