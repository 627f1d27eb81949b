// The robustness study (docs/robustness.md): every controller and policy
// over a grid of conditions on the same tracks with the same noise. A
// condition is data — a name, the perturbation group it belongs to, its
// magnitude along that group's axis, and `--set` overrides applied to the
// base config — so the grid, a user's conditions file and domain
// randomisation all describe worlds the same way; the driving is the one
// evaluation harness (eval/evaluate.h).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "config/config.h"
#include "control/controller.h"
#include "eval/evaluate.h"

namespace pf {

struct Condition {
  std::string name;       // e.g. "delay 0.2 s"
  std::string group;      // e.g. "action_delay"; conditions of a group share a figure
  double magnitude = 0.0; // position on the group's axis
  std::vector<std::string> overrides;  // "section.key=value", applied in order
};

// The built-in grid: the paper's world, each perturbation alone at three
// magnitudes, the dynamic model at mu = 1.0 and 0.6 on friction-limited
// paths, and the combined "realistic" and "autoware" conditions.
std::vector<Condition> DefaultConditions();

// A TOML file of [[condition]] tables with keys name, group, magnitude and
// set (an array of "section.key=value" strings). Errors name file and line.
std::vector<Condition> LoadConditions(const std::string& file);

// The base config with a condition's overrides applied and validated;
// throws pf::Error naming the condition.
Config ApplyCondition(const Config& base, const Condition& c);

// Something to drive: built afresh for every condition from that
// condition's config (so a controller may use the condition's nominal
// values, e.g. the dead time it compensates).
struct Entrant {
  std::string name;
  std::function<std::unique_ptr<Controller>(const Config&)> make;
};

// Every registered controller; for those that can compensate a dead time
// (Stanley, MPC) also a "+dc" variant told the condition's nominal
// perturb.action_delay; and one entrant per policy file, named after its
// folder (models/robust/policy.safetensors -> "policy:robust"). With
// `shield`, each policy also under the runtime monitor of the condition's
// [shield] settings ("policy:robust+shield", control/shield.h).
std::vector<Entrant> DefaultEntrants(const std::vector<std::string>& policy_files, bool shield = false);

struct RobustnessRow {
  std::string entrant;
  std::size_t condition = 0;  // index into RobustnessResult::conditions
  EvalResult result;          // without per-step logs
};

struct RobustnessResult {
  std::vector<Condition> conditions;
  std::vector<std::string> entrants;
  EvalParams tracks;                // the test tracks, unless `paths` names them
  std::vector<std::string> paths;   // the user paths' names in order (track/path_folder.h); empty: test tracks
  std::vector<RobustnessRow> rows;  // condition-major, entrants in order
  std::string provenance_json;      // a JSON object (eval/provenance.h); empty: not recorded
};

// Drives every entrant in every condition on the same tracks; `threads`
// workers (results do not depend on it). `progress` (may be empty) is told
// each finished row. With `paths` (not empty) the tracks are those paths in
// order (EvaluateOnPaths: a user path keeps its own v_ref, so a condition's
// path.* settings do not change it) and `tracks` is unused.
RobustnessResult RunRobustness(const Config& base, const std::vector<Condition>& conditions,
                               const std::vector<Entrant>& entrants, const EvalParams& tracks, int threads,
                               const std::function<void(const RobustnessRow&)>& progress,
                               const std::vector<NamedPath>& paths = {});

std::string RobustnessCsv(const RobustnessResult& r);       // long format, one row per entrant x condition
std::string RobustnessJson(const RobustnessResult& r);
std::string RobustnessMarkdown(const RobustnessResult& r);  // conditions x entrants: completed, avg cte

// Writes robustness.{json,csv,md} and figures/robustness_<group>_{completion,cte}.svg into dir.
// robustness.json last: a folder is a complete study exactly when it holds it.
void WriteRobustness(const RobustnessResult& r, const std::string& dir);

// Before a folder is written again: removes an earlier study's files there,
// robustness.json first. Other files stay.
void ClearRobustness(const std::string& dir);

}  // namespace pf
