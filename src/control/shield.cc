#include "control/shield.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/io.h"
#include "track/local_projection.h"

namespace pf {

const RangeTable<ShieldParams>& ShieldParams::Ranges() {
  using P = ShieldParams;
  const Range horizon_range = Range::Closed(0.0, 10.0).Unit("s");
  static const RangeTable<P> table = {
      {"shield.horizon", &P::horizon, horizon_range},
      {"shield.hold_time", &P::hold_time, horizon_range},  // and <= shield.horizon
      {"shield.cte_envelope", &P::cte_envelope, Range::OpenLow(0.0, 100.0).Unit("m")},
      {"shield.heading_envelope_deg", &P::heading_envelope_deg, Range::OpenLow(0.0, 180.0).Unit("deg")},
      {"shield.out_of_distribution", &P::out_of_distribution, Range::Any()},
      {"shield.ood_margin", &P::ood_margin, Range::Closed(0.0, 100.0)},
      {"shield.ood_distance", &P::ood_distance, Range::OpenLow(0.0, 1000.0)},
      {"shield.hot_standby", &P::hot_standby, Range::Any()},
      {"shield.release_steps", &P::release_steps, Range::Closed(1, 100000)},
      {"shield.release_fraction", &P::release_fraction, Range::OpenLow(0.0, 1.0)},
      {"shield.release_backoff", &P::release_backoff, Range::Closed(1.0, 100.0)},
  };
  return table;
}

std::string ShieldParams::CheckRules() const {
  if (!(hold_time <= horizon)) return ValueError("shield.hold_time", hold_time, "must be <= shield.horizon");
  return {};
}

std::string ShieldParams::Validate() const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  return CheckRules();
}

ShieldMonitor::ShieldMonitor(const ShieldParams& p, std::optional<ObsStats> stats,
                             std::unique_ptr<Controller> predictor)
    : p_(p), stats_(std::move(stats)), predictor_(std::move(predictor)) {
  if (const std::string err = p.Validate(); !err.empty()) throw Error(err);
  if (!predictor_) throw Error("shield: the prediction needs a controller (shield.predict_with)");
}

namespace {

// The env-style projection of a predicted rear axle, as a controller's input.
Projection AsProjection(const Path& path, const LocalProjection& lp) {
  Projection p;
  p.segment = std::min(lp.segment, path.segments() - 1);
  p.t = std::clamp(lp.t, 0.0, 1.0);
  p.s = lp.s;
  p.cte = std::abs(lp.lateral);
  p.v_ref = path.VRefAt(lp.s);
  p.last_segment = p.segment + 1 == path.segments();
  return p;
}

}  // namespace

ShieldAssessment ShieldMonitor::Assess(const ControlInput& in, const Action& proposed, double envelope_scale) {
  ShieldAssessment a;
  if (!std::isfinite(proposed[0]) || !std::isfinite(proposed[1])) {
    a.triggers |= kTriggerNonFinite;  // nothing to predict with
    return a;
  }
  if (checks_distribution()) {
    a.ood_feature = FirstFeatureOutside(*stats_, in.observation, p_.ood_margin);
    a.ood_distance = ObsDistance(*stats_, in.observation);
    if (a.ood_feature >= 0 || a.ood_distance > p_.ood_distance * stats_->distance_max)
      a.triggers |= kTriggerOutOfDistribution;
  }
  // From the estimated state on the nominal model: the proposal (clipped
  // as the env clips it) for the first hold steps, then the prediction's
  // controller; k = 0 checks the state itself.
  const VehicleParams& vp = in.vehicle;
  const Path& path = in.path;
  const double cte_limit = p_.cte_envelope * envelope_scale;
  const double heading_limit = p_.heading_envelope_deg * kDegToRad * envelope_scale;
  const Action held{std::clamp(proposed[0], -1.0, 1.0), std::clamp(proposed[1], -1.0, 1.0)};
  const int steps = static_cast<int>(std::lround(p_.horizon / vp.dt));
  const int hold_steps = std::max(1, static_cast<int>(std::lround(p_.hold_time / vp.dt)));
  VehicleState s = in.state;
  Projection proj = in.projection;
  LocalProjection lp = ProjectLocal(path, s.x, s.y, proj.segment, proj.s + 1.0);
  for (int k = 0; k <= steps; ++k) {
    if (k > 0) {
      Action u = held;
      if (k > hold_steps) {
        const ControlInput at{s, path, proj, vp, in.time + (k - 1) * vp.dt, in.observation};
        if (k == hold_steps + 1) predictor_->Reset(at);
        u = predictor_->Act(at);
      }
      s = StepVehicle(vp, s, u[0] * vp.max_steer(), u[1] * vp.max_accel);
      if (s.v <= 0.0) {
        a.triggers |= kTriggerPredictedStop;
        break;
      }
      // Search forward from the last projection, a step's travel and a metre beyond.
      lp = ProjectLocal(path, s.x, s.y, lp.segment, lp.s + std::abs(s.v) * vp.dt + 1.0);
      proj = AsProjection(path, lp);
    }
    a.predicted_max_cte = std::max(a.predicted_max_cte, std::abs(lp.lateral));
    a.predicted_max_heading = std::max(a.predicted_max_heading, std::abs(WrapAngle(s.theta - lp.heading_smooth)));
    if (lp.s >= path.length()) break;  // the episode ends there
  }
  if (a.predicted_max_cte > cte_limit) a.triggers |= kTriggerPredictedCte;
  if (a.predicted_max_heading > heading_limit) a.triggers |= kTriggerPredictedHeading;
  return a;
}

ShieldController::ShieldController(std::unique_ptr<Controller> primary, std::unique_ptr<Controller> fallback,
                                   ShieldMonitor monitor)
    : primary_(std::move(primary)), fallback_(std::move(fallback)), monitor_(std::move(monitor)) {
  if (!primary_ || !fallback_) throw Error("shield: needs a primary and a fallback controller");
}

void ShieldController::Reset(const ControlInput& in) {
  primary_->Reset(in);
  fallback_->Reset(in);
  fallback_driving_ = false;
  clean_steps_ = 0;
  handovers_ = 0;
  last_ = Supervision{};
  assessment_ = ShieldAssessment{};
}

Action ShieldController::Act(const ControlInput& given) {
  const Action proposed = primary_->Act(given);
  // The distribution check asks about what the primary acted on.
  const Observation* seen = primary_->acted_on_observation();
  const ControlInput in = seen ? ControlInput{given.state, given.path, given.projection, given.vehicle, given.time, *seen}
                               : given;
  const ShieldParams& p = monitor_.params();
  last_ = Supervision{};
  if (!fallback_driving_) {
    assessment_ = monitor_.Assess(in, proposed, 1.0);
    last_.triggers = assessment_.triggers;
    if (assessment_.triggers == 0) {
      if (p.hot_standby) fallback_->Act(in);  // keeps its plan current; the action is not sent
      return proposed;
    }
    fallback_driving_ = true;
    clean_steps_ = 0;
    ++handovers_;
    last_.handed_over = true;
    if (!p.hot_standby) fallback_->Reset(in);  // its plan (if any) is from the last time it drove
  } else {
    const ShieldAssessment release = monitor_.Assess(in, proposed, p.release_fraction);
    // Clean under the tightened envelopes implies clean under the full ones.
    assessment_ = release.triggers == 0 ? release : monitor_.Assess(in, proposed, 1.0);
    last_.triggers = assessment_.triggers;
    clean_steps_ = release.triggers == 0 ? clean_steps_ + 1 : 0;
    // A double: after enough hand-overs the threshold exceeds any int (or
    // becomes infinite), and the primary never drives again this episode.
    const double needed = p.release_steps * std::pow(p.release_backoff, handovers_ - 1);
    if (clean_steps_ >= needed) {
      fallback_driving_ = false;
      clean_steps_ = 0;
      if (p.hot_standby) fallback_->Act(in);
      return proposed;
    }
  }
  last_.fallback_acted = true;
  return fallback_->Act(in);
}

}  // namespace pf
