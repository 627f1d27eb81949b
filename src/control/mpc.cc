#include "control/mpc.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "common/error.h"
#include "common/io.h"
#include "control/delay_predictor.h"
#include "control/mpc_dynamic.h"
#include "control/mpc_kinematic_lag.h"
#include "track/local_projection.h"

namespace pf {

const RangeTable<KalmanParams>& KalmanParams::Ranges() {
  using P = KalmanParams;
  const Range sigma = Range::OpenLow(0.0, 10.0);
  static const RangeTable<P> table = {
      {"kalman_pose_sigma", &P::pose_sigma, sigma.Unit("m")},
      {"kalman_heading_sigma", &P::heading_sigma, Range::OpenLow(0.0, 1.0).Unit("rad")},
      {"kalman_speed_sigma", &P::speed_sigma, sigma.Unit("m/s")},
      {"kalman_pose_drift", &P::pose_drift, Range::Closed(0.0, 10.0).Unit("m")},
      {"kalman_heading_drift", &P::heading_drift, Range::Closed(0.0, 1.0).Unit("rad")},
      {"kalman_speed_drift", &P::speed_drift, Range::Closed(0.0, 10.0).Unit("m/s")},
      {"kalman_wheelbase_sigma", &P::wheelbase_sigma, Range::Closed(0.0, 5.0).Unit("m")},
      {"kalman_wheelbase_drift", &P::wheelbase_drift, Range::Closed(0.0, 1.0).Unit("m")},
      {"kalman_steer_bias_sigma", &P::steer_bias_sigma, Range::Closed(0.0, 0.2).Unit("rad")},
      {"kalman_steer_bias_drift", &P::steer_bias_drift, Range::Closed(0.0, 0.1).Unit("rad")},
  };
  return table;
}

std::string KalmanParams::Validate(const std::string& section) const {
  return CheckRanges(*this, Ranges(), section + ".");
}

void KeepFilterParametersPlausible(double nominal_wheelbase, double* wheelbase, double* steer_bias) {
  *wheelbase = std::clamp(*wheelbase, 0.5 * nominal_wheelbase, 2.0 * nominal_wheelbase);
  *steer_bias = std::clamp(*steer_bias, -0.1, 0.1);
}

const RangeTable<MpcParams>& MpcParams::Ranges() {
  using P = MpcParams;
  const Range weight = Range::Closed(0.0, 1e6);
  static const RangeTable<P> table = {
      {"mpc.horizon", &P::horizon, Range::Closed(1, 200)},
      {"mpc.max_iterations", &P::max_iterations, Range::Closed(1, 1000)},
      {"mpc.cold_iterations", &P::cold_iterations, Range::Closed(1, 10000)},
      {"mpc.tolerance", &P::tolerance, Range::Closed(0.0, 1.0)},
      {"mpc.w_cte", &P::w_cte,
       Range::OpenLow(0.0, weight.hi().value).Note("the cross-track error is what the MPC tracks")},
      {"mpc.w_speed", &P::w_speed, weight},
      {"mpc.w_heading", &P::w_heading, weight},
      {"mpc.w_steer_rate", &P::w_steer_rate, weight},
      {"mpc.w_accel", &P::w_accel, weight},
      {"mpc.terminal_weight", &P::terminal_weight, weight},
      {"mpc.delay_compensation", &P::delay_compensation, DelayCompensationRange()},
      {"mpc.plan_past_end", &P::plan_past_end, Range::Closed(0.0, 20.0).Unit("s")},
      {"mpc.model", &P::model, RangeOf(VehicleParams::Ranges(), &VehicleParams::model)},
      {"mpc.steer_lag", &P::steer_lag, Range::Closed(0.0, 2.0).Unit("s")},
      {"mpc.accel_lag", &P::accel_lag, Range::Closed(0.0, 2.0).Unit("s")},
      {"mpc.friction", &P::friction, Range::OpenLow(0.0, 2.0)},
      {"mpc.estimate_gain", &P::estimate_gain, Range::OpenLow(0.0, 1.0)},
      {"mpc.longitudinal", &P::longitudinal, Range::OneOf({"plan", "speed"})},
      {"mpc.estimator", &P::estimator, Range::OneOf({"measured", "kalman"})},
  };
  return table;
}

std::string MpcParams::Validate() const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  if (estimator == "kalman" && estimate_gain != 1.0)
    return "mpc.estimate_gain = " + FormatExact(estimate_gain) +
           ": the constant-gain observer is for mpc.estimator = \"measured\"; the Kalman filter has its own gains";
  if (std::string err = kalman.Validate("mpc"); !err.empty()) return err;
  return speed.Validate("mpc");
}

IlqrSettings IlqrSettingsOf(const MpcParams& p) {
  IlqrSettings s;
  s.horizon = p.horizon;
  s.max_iterations = p.max_iterations;
  s.cold_iterations = p.cold_iterations;
  s.tolerance = p.tolerance;
  s.plan_past_end = p.plan_past_end;
  s.weights = MpcWeights{p.w_cte, p.w_speed, p.w_heading, p.w_steer_rate, p.w_accel, p.terminal_weight};
  return s;
}

namespace {

const MpcParams& Checked(const MpcParams& p) {
  const std::string err = p.Validate();
  if (!err.empty()) throw Error(err);
  return p;
}

std::vector<MpcControl> ToControls(const std::vector<MpcVec2>& plan) {
  std::vector<MpcControl> out;
  for (const MpcVec2& u : plan) out.push_back(MpcControl{u[0], u[1]});
  return out;
}

// The planner on one prediction model: the dead-time predictor over the
// model, the tracking of what the sensors do not measure, the solver.
template <class Model>
class ModelPlanner : public MpcPlanner {
 public:
  using State = typename Model::State;

  ModelPlanner(const MpcParams& p, const Model& model, double dt)
      : model_(model),
        solver_(IlqrSettingsOf(p)),
        gain_(p.estimate_gain),
        nominal_wheelbase_(model.limits().L),
        filter_(p.kalman),
        kalman_(p.estimator == "kalman") {
    pending_.Configure(p.delay_compensation, dt);
    told_steps_ = pending_.steps();
  }

  void Reset(const ControlInput& in) override {
    solver_.Reset();
    pending_.Reset();
    model_.SetWheelbase(nominal_wheelbase_);
    model_.SetSteerBias(0.0);
    tracked_ = model_.Initial(in.state);
    filter_.Reset(tracked_, nominal_wheelbase_);
    started_ = false;
  }

  Action Act(const ControlInput& in) override {
    State now;
    if (kalman_) {
      // The filter: its prediction through the command that acted during
      // the last step (none before the first), corrected by the estimate.
      if (started_) filter_.Predict(&model_, applied_);
      now = filter_.Correct(in.state);
    } else {
      // The state now: the estimate, and the model's own prediction of what
      // it does not measure.
      now = model_.FromEstimate(in.state, tracked_);
    }
    started_ = true;
    // A constant-gain observer on the pose and speed: the estimate pulls
    // the model's own prediction towards itself by gain_ (1: the estimate
    // as it is).
    if (!kalman_ && gain_ < 1.0) {
      for (int i = 0; i < 4; ++i) {
        const double innovation = i == 2 ? WrapAngle(now[i] - tracked_[i]) : now[i] - tracked_[i];
        now[i] = tracked_[i] + gain_ * innovation;
      }
    }
    // With dead-time compensation the plan starts where the car will be
    // when this command reaches it: through the pending commands, oldest
    // first.
    State start = now;
    const int offset = pending_.steps() - told_steps_;
    for (int k = offset; k < pending_.steps(); ++k) start = model_.Apply(start, pending_.pending(k));
    const MpcVec2 u = solver_.Solve(model_, in.path, start, in.projection.segment);
    const Action a = model_.CommandOf(start, u);
    solver_.Shift();
    // The command that acts during this step (the oldest pending one under
    // a dead time), through the model: what the car will be at the next Act.
    applied_ = told_steps_ > 0 ? pending_.pending(offset) : a;
    tracked_ = model_.Apply(now, applied_);
    pending_.Record(a);
    now_ = now;
    return a;
  }

  void Sent(const Action& sent) override {
    // Without a dead time the sent command acts during this step.
    if (told_steps_ == 0) {
      applied_ = sent;
      tracked_ = model_.Apply(now_, sent);
    }
    pending_.ReplaceNewest(sent);
  }

  void Retell(double delay, double steer_lag, double accel_lag, double dt) override {
    const int steps = static_cast<int>(std::lround(delay / dt));
    if (steps < 0 || steps > pending_.steps())
      throw Error("mpc: told a dead time of " + FormatExact(delay) + " s, beyond the " +
                  FormatExact(pending_.steps() * dt) + " s it remembers commands for");
    told_steps_ = steps;
    if constexpr (std::is_same_v<Model, KinematicLagModel>) {
      model_.SetLags(steer_lag, accel_lag);
    } else {
      throw Error("mpc: only the kinematic model with lags can be told other lags while it drives");
    }
  }

  const MpcStats& stats() const override { return solver_.stats(); }
  VehicleState predicted_next() const override { return model_.Vehicle(tracked_); }
  std::vector<MpcControl> planned_controls() const override { return ToControls(solver_.plan()); }
  std::vector<VehicleState> planned_states() const override {
    std::vector<VehicleState> out;
    for (const State& x : solver_.states()) out.push_back(model_.Vehicle(x));
    return out;
  }
  int state_size() const override { return Model::kStates; }

 private:
  Model model_;
  IlqrSolver<Model> solver_;
  double gain_ = 1.0;
  double nominal_wheelbase_;
  StateFilter<Model> filter_;  // mpc.estimator = "kalman"
  bool kalman_;
  bool started_ = false;        // an Act since the Reset
  Action applied_{0.0, 0.0};    // the command acting during the step after the last Act
  State tracked_ = State::Zero();
  State now_ = State::Zero();  // the state the last Act started from
  // The dead time it predicts through, in steps (at most the ring's: the
  // commands it remembers); Retell changes it.
  int told_steps_ = 0;
  DelayPredictor pending_;  // the commands sent and not yet applied (its ring; the model predicts through them)
};

std::unique_ptr<MpcPlanner> MakePlanner(const MpcParams& p, const VehicleParams& vp) {
  if (p.model == "dynamic")
    return std::make_unique<ModelPlanner<DynamicModel>>(p, DynamicModel(vp, p.steer_lag, p.accel_lag, p.friction),
                                                        vp.dt);
  if (p.steer_lag > 0.0 || p.accel_lag > 0.0)
    return std::make_unique<ModelPlanner<KinematicLagModel>>(p, KinematicLagModel(vp, p.steer_lag, p.accel_lag),
                                                             vp.dt);
  return std::make_unique<ModelPlanner<KinematicModel>>(p, KinematicModel(vp), vp.dt);
}

bool SameVehicle(const VehicleParams& a, const VehicleParams& b) {
  return a.dt == b.dt && a.wheelbase == b.wheelbase && a.max_steer_deg == b.max_steer_deg &&
         a.max_steer_rate_deg == b.max_steer_rate_deg && a.max_accel == b.max_accel && a.model == b.model &&
         a.dynamic.mass == b.dynamic.mass && a.dynamic.yaw_inertia == b.dynamic.yaw_inertia &&
         a.dynamic.cg_to_front == b.dynamic.cg_to_front &&
         a.dynamic.cornering_stiffness_front == b.dynamic.cornering_stiffness_front &&
         a.dynamic.cornering_stiffness_rear == b.dynamic.cornering_stiffness_rear &&
         a.dynamic.blend_speed_low == b.dynamic.blend_speed_low &&
         a.dynamic.blend_speed_high == b.dynamic.blend_speed_high;
}

}  // namespace

MpcSolver::MpcSolver(const MpcParams& p) : p_(Checked(p)), solver_(IlqrSettingsOf(p)) {}

MpcControl MpcSolver::Solve(const Path& path, const VehicleParams& vp, const VehicleState& x0,
                            std::size_t segment_hint) {
  const KinematicModel model(vp);
  const MpcVec2 u = solver_.Solve(model, path, model.Initial(x0), segment_hint);
  return MpcControl{u[0], u[1]};
}

std::vector<MpcControl> MpcSolver::plan() const { return ToControls(solver_.plan()); }

std::vector<VehicleState> MpcSolver::states() const {
  std::vector<VehicleState> out;
  for (const KinematicModel::State& x : solver_.states()) out.push_back(KinematicModel::Vehicle(x));
  return out;
}

MpcController::MpcController(const MpcParams& p) : p_(Checked(p)) {
  planner_ = MakePlanner(p_, planner_vehicle_);
}

void MpcController::Retell(double delay, double steer_lag, double accel_lag) {
  planner_->Retell(delay, steer_lag, accel_lag, planner_vehicle_.dt);
}

void MpcController::Reset(const ControlInput& in) {
  // The planner is made for the nominal vehicle it is given (once; again
  // only if that changes).
  if (!SameVehicle(in.vehicle, planner_vehicle_)) {
    planner_vehicle_ = in.vehicle;
    planner_ = MakePlanner(p_, planner_vehicle_);
  }
  planner_->Reset(in);
}

Action MpcController::Act(const ControlInput& in) {
  Action a = planner_->Act(in);
  if (p_.longitudinal == "speed") {
    a[1] = SpeedCommand(p_.speed, in);
    planner_->Sent(a);
  }
  return a;
}

}  // namespace pf
