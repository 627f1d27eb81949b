// The operating domain (docs/safety.md, "Operating domain"): where each
// controller can be trusted. A grid over what makes a track hard — the
// path's average reference speed v_avg (path.v_avg_min = path.v_avg_max),
// the range of the generator's steering requests (path.steer_req_max_deg,
// i.e. how curvy the path is) — and one setting of the world at a few
// magnitudes (by default the dead time perturb.action_delay of the
// robustness suite, docs/robustness.md). In every cell each entrant drives
// the same tracks_per_cell tracks (seeds first_seed, first_seed + 1, ...,
// generated with the cell's settings); a cell is in the entrant's domain
// when it completes all of them.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "config/config.h"
#include "eval/evaluate.h"
#include "study/robustness.h"

namespace pf {

struct DomainParams {
  // Each in the generator's range (of path.v_avg_min, path.steer_req_max_deg).
  std::vector<double> v_avg = {5, 10, 15, 20, 25, 30};  // [m/s]
  std::vector<double> steer_deg = {10, 20, 30, 40, 50};  // [deg] steering ranges
  // A "section.key" setting swept as the third axis (empty: none) and its
  // values; the nominal world is the first magnitude 0.
  std::string axis = "perturb.action_delay";
  std::vector<double> magnitudes = {0.0, 0.1};
  int tracks_per_cell = 5;
  std::uint64_t first_seed = 1'000'000'000'000ULL;      // test seeds (>= 1e12)
  int threads = 2;                                      // the results do not depend on it

  std::string Validate() const;
};

struct DomainCell {
  std::size_t entrant = 0;    // index into DomainResult::entrants
  double v_avg = 0.0, steer_deg = 0.0, magnitude = 0.0;
  EvalResult result;          // without per-step logs
};

struct DomainResult {
  DomainParams params;
  std::vector<std::string> entrants;
  // Magnitude-major, then steering range, then v_avg, then entrant.
  std::vector<DomainCell> cells;
};

// The base config with a cell's settings; throws pf::Error naming the cell
// if they are invalid.
Config DomainCellConfig(const Config& base, const DomainParams& p, double v_avg, double steer_deg, double magnitude);

// Drives every entrant in every cell. `progress` (may be empty) is told
// each finished cell.
DomainResult RunDomain(const Config& base, const std::vector<Entrant>& entrants, const DomainParams& p,
                       const std::function<void(const DomainCell&)>& progress = nullptr);

// The named classical controllers and, per policy file, the policy (named
// after its folder as in `robustness`) and with `shield` the policy under
// the runtime monitor ("policy:default+shield").
std::vector<Entrant> DomainEntrants(const std::vector<std::string>& controllers,
                                    const std::vector<std::string>& policy_files, bool shield);

// Tracks that `fallback` completed and `shielded` did not, over all cells
// (the shield should complete wherever its fallback alone does); -1 if
// either entrant is missing.
int ShieldShortfall(const DomainResult& r, const std::string& shielded, const std::string& fallback);

std::string DomainCsv(const DomainResult& r);  // long format: one row per entrant x cell
std::string DomainMarkdown(const DomainResult& r, const std::string& fallback);

// Writes domain.{csv,md} and figures/domain_{completion,cte}_<k>.svg (one
// heat map per magnitude, a panel per entrant).
// domain.md last: a folder is a complete map exactly when it holds it.
void WriteDomain(const DomainResult& r, const std::string& fallback, const std::string& dir);
// Before a folder is written again: an earlier map's files, domain.md first.
void ClearDomain(const std::string& dir);

}  // namespace pf
