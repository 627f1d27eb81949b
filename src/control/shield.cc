#include "control/shield.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/io.h"
#include "track/local_projection.h"

namespace pf {

std::string ShieldParams::Validate() const {
  auto bad = [](const char* key, const std::string& value, const char* why) {
    return std::string("shield.") + key + " = " + value + ": " + why;
  };
  if (!(horizon >= 0.0 && horizon <= 10.0)) return bad("horizon", FormatExact(horizon), "must be in [0, 10] s");
  if (!(hold_time >= 0.0 && hold_time <= horizon))
    return bad("hold_time", FormatExact(hold_time), "must be in [0, shield.horizon] s");
  if (!(cte_envelope > 0.0 && cte_envelope <= 100.0))
    return bad("cte_envelope", FormatExact(cte_envelope), "must be in (0, 100] m");
  if (!(heading_envelope_deg > 0.0 && heading_envelope_deg <= 180.0))
    return bad("heading_envelope_deg", FormatExact(heading_envelope_deg), "must be in (0, 180] deg");
  if (!(ood_margin >= 0.0 && ood_margin <= 100.0))
    return bad("ood_margin", FormatExact(ood_margin), "must be in [0, 100]");
  if (!(ood_distance > 0.0 && ood_distance <= 1000.0))
    return bad("ood_distance", FormatExact(ood_distance), "must be in (0, 1000]");
  if (!(release_steps >= 1 && release_steps <= 100000))
    return bad("release_steps", std::to_string(release_steps), "must be in [1, 100000]");
  if (!(release_fraction > 0.0 && release_fraction <= 1.0))
    return bad("release_fraction", FormatExact(release_fraction), "must be in (0, 1]");
  if (!(release_backoff >= 1.0 && release_backoff <= 100.0))
    return bad("release_backoff", FormatExact(release_backoff), "must be in [1, 100]");
  return {};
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
