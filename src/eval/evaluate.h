// The evaluation harness (docs/environment.md, "Metrics"): drives any Controller over test
// tracks and computes the paper's Table I metrics per track and on average.
//
// Test tracks are generated from seeds kTestSeedBase, kTestSeedBase + 1, ...;
// training derives its episode seeds below kTestSeedBase (see
// train/trainer.h), so no test track is ever seen in training.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/range_check.h"
#include "control/controller.h"
#include "env/env.h"
#include "eval/provenance.h"
#include "track/path_folder.h"

namespace pf {


struct EvalParams {
  int tracks = 10;                            // number of test tracks
  std::uint64_t first_seed = kTestSeedBase;   // seed of the first test track

  // Each field's range ("eval.<key>").
  static const RangeTable<EvalParams>& Ranges();
  // "" if every field is in its range, else "eval.<key> = <value>: <why>".
  std::string Validate() const;
};

// One row of a per-step log: the true state after the step, the clipped
// normalised action the controller gave (a0, a1), the metrics, then what the
// controller saw next (the estimated state) and the action that reached the
// actuators in this step (the one given action_delay earlier).
struct StepRecord {
  double t, x, y, theta, v, delta, a0, a1, cte, v_ref, s, reward;
  double signed_cte;                            // [m] > 0 left of the path
  double est_x, est_y, est_theta, est_v;        // the sensors' estimate
  double applied_a0, applied_a1;
  // Under a supervising controller (control/shield.h): who gave the action
  // (0: the primary, 1: the fallback; -1: not supervised) and the triggers
  // the primary's proposal raised (control/supervision.h).
  int actor = -1;
  unsigned triggers = 0;
};

// What a supervising controller did over one track (docs/safety.md).
struct SupervisionSummary {
  bool active = false;             // the controller was a supervisor
  std::string primary, fallback;   // their names
  int fallback_steps = 0;          // steps the fallback's action was sent
  int handovers = 0;               // times control passed to the fallback
  std::array<int, kNumShieldTriggers> handover_causes{};  // hand-overs each trigger took part in
  int steps = 0;

  // Share of the steps the fallback drove, in [0, 1].
  double intervention_rate() const { return steps > 0 ? static_cast<double>(fallback_steps) / steps : 0.0; }
};

struct TrackMetrics {
  std::uint64_t seed = 0;
  double avg_cte = 0.0;         // [m] mean over steps
  double max_cte = 0.0;         // [m]
  double avg_abs_dv = 0.0;      // [m/s] mean |v - v_ref| over steps
  double max_abs_dv = 0.0;      // [m/s]
  double completion_pct = 0.0;  // [%] of the path's length reached
  double avg_reward = 0.0;      // mean reward per step (not in Table I; training's validation score)
  // The sum of the environment's reward over the episode (PathFollowEnv::Reward
  // with the config's [reward] settings); not in results.json. An average's
  // is the mean over its tracks.
  double episode_return = 0.0;
  int steps = 0;
  EndReason end_reason = EndReason::kNone;
};

struct TrackResult {
  TrackMetrics metrics;
  std::string name;                   // a user path's name (its file's stem); empty: a test track, by its seed
  Path path;
  std::vector<StepRecord> log;        // empty unless requested
  double act_seconds_sum = 0.0;       // wall time spent in Controller::Act
  double act_seconds_max = 0.0;
  std::vector<double> act_seconds;    // per step
  SupervisionSummary supervision;     // inactive unless the controller supervises
};

struct EvalResult {
  std::string controller;
  std::vector<TrackResult> tracks;
  TrackMetrics average;               // seed and end_reason unused; steps = mean
  // Compute time of Controller::Act over all steps of all tracks [s].
  double act_seconds_mean = 0.0, act_seconds_median = 0.0, act_seconds_max = 0.0;
  Provenance provenance;              // what was evaluated; set by the front end, empty: not written
};

// Runs one episode on the env's current path (the env must be freshly Reset).
TrackResult RunEpisode(PathFollowEnv& env, Controller& controller, bool keep_log);

// Metrics of one finished episode from its per-step cte and |dv|.
TrackMetrics ComputeMetrics(const std::vector<double>& cte, const std::vector<double>& abs_dv,
                            double final_progress, EndReason reason);

// Mean of every metric over the tracks (the Table I "Avg" row).
TrackMetrics AverageMetrics(const std::vector<TrackResult>& tracks);

// The tracks' supervision summed (active if any track's was), e.g. the
// intervention rate over all steps of an evaluation.
SupervisionSummary TotalSupervision(const EvalResult& r);

// Whether any of `items` was driven under a supervisor, `result_of(item)`
// giving its EvalResult: a study's files get the supervision columns only
// then (without one they are unchanged).
template <typename Items, typename ResultOf>
bool AnySupervised(const Items& items, ResultOf result_of) {
  for (const auto& item : items)
    if (TotalSupervision(result_of(item)).active) return true;
  return false;
}

// Tracks that reached the path's end, and the largest per-track max cte [m].
int CompletedTracks(const EvalResult& r);
double WorstMaxCte(const EvalResult& r);

// Evaluates on test tracks params.first_seed .. + params.tracks - 1.
EvalResult EvaluateOnSeeds(Controller& controller, PathFollowEnv& env, const EvalParams& params,
                           bool keep_log);

// The same with each track driven in its own world: condition(seed) is set
// on the env before that track (e.g. drawn by domain randomisation).
using TrackCondition = std::function<PerturbParams(std::uint64_t seed)>;
EvalResult EvaluateOnSeeds(Controller& controller, PathFollowEnv& env, const EvalParams& params,
                           bool keep_log, const TrackCondition& condition);

// Evaluates on one given path (e.g. loaded from a user's CSV); its seed is 0.
EvalResult EvaluateOnPath(Controller& controller, PathFollowEnv& env, const Path& path, bool keep_log);

// Evaluates on the given paths in order (e.g. a folder's, track/path_folder.h):
// track k is named paths[k].name, its seed is 0 and its sensor noise is that
// of test track k (noise seed kTestSeedBase + k), so a folder holding the
// generated test tracks 1..N is driven exactly as EvaluateOnSeeds drives them
// (only the progress of a track not completed can differ in its last digits:
// a generated path measures it along the curve it was resampled from).
EvalResult EvaluateOnPaths(Controller& controller, PathFollowEnv& env, const std::vector<NamedPath>& paths,
                           bool keep_log);

}  // namespace pf
