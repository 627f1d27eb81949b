#include "eval/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "common/error.h"

namespace pf {

const RangeTable<EvalParams>& EvalParams::Ranges() {
  static const RangeTable<EvalParams> table = {
      {"eval.tracks", &EvalParams::tracks, Range::Closed(1, 10000)},
      {"eval.first_seed", &EvalParams::first_seed,
       Range::AtLeast(static_cast<double>(kTestSeedBase)).Note("test seeds: the seeds below are training seeds")},
  };
  return table;
}

// The seeds are first_seed + k: with first_seed <= 2^63 - 1 and at most
// 10000 tracks the last one cannot wrap around past 2^64 - 1 to a training
// seed, wherever the parameters come from (CLI, config, Python, domain).
static_assert(kMaxConfigInteger + 10000 > kMaxConfigInteger, "the test seeds cannot wrap around");

std::string EvalParams::Validate() const {
  if (std::string err = CheckRanges(*this, Ranges()); !err.empty()) return err;
  if (first_seed > kMaxConfigInteger)
    return "eval.first_seed = " + std::to_string(first_seed) + ": at most 2^63 - 1 = " +
           std::to_string(kMaxConfigInteger) + ", the largest integer a config file holds";
  return "";
}

TrackMetrics ComputeMetrics(const std::vector<double>& cte, const std::vector<double>& abs_dv,
                            double final_progress, EndReason reason) {
  TrackMetrics m;
  m.steps = static_cast<int>(cte.size());
  for (std::size_t i = 0; i < cte.size(); ++i) {
    m.avg_cte += cte[i];
    m.avg_abs_dv += abs_dv[i];
    m.max_cte = std::max(m.max_cte, cte[i]);
    m.max_abs_dv = std::max(m.max_abs_dv, abs_dv[i]);
  }
  if (!cte.empty()) {
    m.avg_cte /= static_cast<double>(cte.size());
    m.avg_abs_dv /= static_cast<double>(cte.size());
  }
  m.completion_pct = 100.0 * final_progress;
  m.end_reason = reason;
  return m;
}

namespace {

// Left of the path's direction is positive: the sign of the cross product of
// the segment's direction and the offset from the projected point.
double SignedCte(const Path& path, const Projection& p, const VehicleState& st) {
  const std::size_t i = p.segment;
  const double tx = path.x[i + 1] - path.x[i], ty = path.y[i + 1] - path.y[i];
  const double px = path.x[i] + p.t * tx, py = path.y[i] + p.t * ty;
  const double cross = tx * (st.y - py) - ty * (st.x - px);
  return cross >= 0.0 ? p.cte : -p.cte;
}

void RecordSupervision(const Supervision& sv, TrackResult* r, bool keep_log) {
  SupervisionSummary& sum = r->supervision;
  sum.active = true;
  ++sum.steps;
  sum.fallback_steps += sv.fallback_acted;
  if (sv.handed_over) {
    ++sum.handovers;
    for (int k = 0; k < kNumShieldTriggers; ++k) sum.handover_causes[k] += (sv.triggers >> k) & 1u;
  }
  if (keep_log) {
    r->log.back().actor = sv.fallback_acted ? 1 : 0;
    r->log.back().triggers = sv.triggers;
  }
}

}  // namespace

TrackResult RunEpisode(PathFollowEnv& env, Controller& controller, bool keep_log) {
  using Clock = std::chrono::steady_clock;
  TrackResult r;
  controller.Reset(env.control_input());
  std::vector<double> cte, abs_dv;
  cte.reserve(static_cast<std::size_t>(env.time_limit_steps()));
  r.act_seconds.reserve(static_cast<std::size_t>(env.time_limit_steps()));
  abs_dv.reserve(static_cast<std::size_t>(env.time_limit_steps()));
  StepResult step;
  double progress = 0.0, reward_sum = 0.0;
  while (!env.done()) {
    const auto t0 = Clock::now();
    const Action a = controller.Act(env.control_input());
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    r.act_seconds_sum += secs;
    r.act_seconds_max = std::max(r.act_seconds_max, secs);
    step = env.Step(a);
    const VehicleState& st = env.state();
    cte.push_back(step.info.cte);
    abs_dv.push_back(std::abs(st.v - step.info.v_ref));
    progress = std::max(progress, step.info.progress);
    reward_sum += step.reward;
    if (keep_log) {
      const Action& c = env.last_action();
      const Action& applied = env.applied_action();
      const VehicleState& est = env.estimated_state();
      r.log.push_back({env.time(), st.x, st.y, st.theta, st.v, st.delta, c[0], c[1], step.info.cte,
                       step.info.v_ref, step.info.s, step.reward, SignedCte(env.path(), env.projection(), st),
                       est.x, est.y, est.theta, est.v, applied[0], applied[1]});
    }
    if (const Supervision* sv = controller.supervision()) RecordSupervision(*sv, &r, keep_log);
    r.act_seconds.push_back(secs);
  }
  if (r.supervision.active) {
    r.supervision.primary = controller.primary_name();
    r.supervision.fallback = controller.fallback_name();
  }
  r.metrics = ComputeMetrics(cte, abs_dv, progress, step.info.end_reason);
  if (r.metrics.steps > 0) r.metrics.avg_reward = reward_sum / r.metrics.steps;
  r.metrics.episode_return = reward_sum;
  return r;
}

TrackMetrics AverageMetrics(const std::vector<TrackResult>& tracks) {
  TrackMetrics a;
  if (tracks.empty()) return a;
  double steps = 0.0;
  for (const TrackResult& t : tracks) {
    a.avg_cte += t.metrics.avg_cte;
    a.max_cte += t.metrics.max_cte;
    a.avg_abs_dv += t.metrics.avg_abs_dv;
    a.max_abs_dv += t.metrics.max_abs_dv;
    a.completion_pct += t.metrics.completion_pct;
    a.avg_reward += t.metrics.avg_reward;
    a.episode_return += t.metrics.episode_return;
    steps += t.metrics.steps;
  }
  const double n = static_cast<double>(tracks.size());
  a.avg_cte /= n;
  a.max_cte /= n;
  a.avg_abs_dv /= n;
  a.max_abs_dv /= n;
  a.completion_pct /= n;
  a.avg_reward /= n;
  a.episode_return /= n;
  a.steps = static_cast<int>(std::lround(steps / n));
  return a;
}

SupervisionSummary TotalSupervision(const EvalResult& r) {
  SupervisionSummary total;
  for (const TrackResult& t : r.tracks) {
    const SupervisionSummary& s = t.supervision;
    if (!s.active) continue;
    total.active = true;
    total.primary = s.primary;
    total.fallback = s.fallback;
    total.fallback_steps += s.fallback_steps;
    total.handovers += s.handovers;
    for (int k = 0; k < kNumShieldTriggers; ++k) total.handover_causes[k] += s.handover_causes[k];
    total.steps += s.steps;
  }
  return total;
}

int CompletedTracks(const EvalResult& r) {
  int n = 0;
  for (const TrackResult& t : r.tracks) n += t.metrics.end_reason == EndReason::kPathCompleted;
  return n;
}

double WorstMaxCte(const EvalResult& r) {
  double w = 0.0;
  for (const TrackResult& t : r.tracks) w = std::max(w, t.metrics.max_cte);
  return w;
}

namespace {

void SummariseTiming(EvalResult* r) {
  std::vector<double> all;
  double sum = 0.0, mx = 0.0;
  long steps = 0;
  for (const TrackResult& t : r->tracks) {
    all.insert(all.end(), t.act_seconds.begin(), t.act_seconds.end());
    sum += t.act_seconds_sum;
    mx = std::max(mx, t.act_seconds_max);
    steps += t.metrics.steps;
  }
  r->act_seconds_mean = steps > 0 ? sum / static_cast<double>(steps) : 0.0;
  r->act_seconds_max = mx;
  if (!all.empty()) {
    std::nth_element(all.begin(), all.begin() + static_cast<long>(all.size() / 2), all.end());
    r->act_seconds_median = all[all.size() / 2];
  }
}

}  // namespace

EvalResult EvaluateOnSeeds(Controller& controller, PathFollowEnv& env, const EvalParams& params,
                           bool keep_log) {
  return EvaluateOnSeeds(controller, env, params, keep_log, nullptr);
}

EvalResult EvaluateOnSeeds(Controller& controller, PathFollowEnv& env, const EvalParams& params,
                           bool keep_log, const TrackCondition& condition) {
  const std::string err = params.Validate();
  if (!err.empty()) throw Error(err);
  EvalResult r;
  r.controller = controller.name();
  for (int k = 0; k < params.tracks; ++k) {
    const std::uint64_t seed = params.first_seed + static_cast<std::uint64_t>(k);
    if (condition) env.SetPerturb(condition(seed));
    env.Reset(seed);
    TrackResult t = RunEpisode(env, controller, keep_log);
    t.metrics.seed = seed;
    t.path = env.path();
    r.tracks.push_back(std::move(t));
  }
  r.average = AverageMetrics(r.tracks);
  SummariseTiming(&r);
  return r;
}

namespace {

// One episode on `path` with sensor noise from `noise_seed`; its seed is 0.
TrackResult RunOnPath(Controller& controller, PathFollowEnv& env, const Path& path, std::uint64_t noise_seed,
                      bool keep_log) {
  env.Reset(path, noise_seed);
  TrackResult t = RunEpisode(env, controller, keep_log);
  t.metrics.seed = 0;
  t.path = env.path();
  return t;
}

EvalResult Finish(const std::string& controller, std::vector<TrackResult> tracks) {
  EvalResult r;
  r.controller = controller;
  r.tracks = std::move(tracks);
  r.average = AverageMetrics(r.tracks);
  SummariseTiming(&r);
  return r;
}

}  // namespace

EvalResult EvaluateOnPath(Controller& controller, PathFollowEnv& env, const Path& path, bool keep_log) {
  std::vector<TrackResult> tracks;
  tracks.push_back(RunOnPath(controller, env, path, 0, keep_log));
  return Finish(controller.name(), std::move(tracks));
}

EvalResult EvaluateOnPaths(Controller& controller, PathFollowEnv& env, const std::vector<NamedPath>& paths,
                           bool keep_log) {
  if (paths.empty()) throw Error("no paths to evaluate on");
  std::vector<TrackResult> tracks;
  for (std::size_t k = 0; k < paths.size(); ++k) {
    TrackResult t = RunOnPath(controller, env, paths[k].path, kTestSeedBase + k, keep_log);
    t.name = paths[k].name;
    tracks.push_back(std::move(t));
  }
  return Finish(controller.name(), std::move(tracks));
}

}  // namespace pf
