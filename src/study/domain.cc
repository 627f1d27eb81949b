#include "study/domain.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>

#include "agent/adaptive_mpc.h"
#include "agent/policy.h"
#include "common/error.h"
#include "common/io.h"
#include "config/controller_factory.h"
#include "control/shield.h"
#include "eval/parallel.h"
#include "common/csv.h"
#include "report/svg_plot.h"

namespace pf {

namespace {

// Empty if there are 1 to 100 values, each in `range`.
std::string ListProblem(const std::string& name, const std::vector<double>& values, const Range& range) {
  if (values.empty() || values.size() > 100) return "domain: " + name + " needs 1 to 100 values";
  for (double v : values)
    if (std::string err = range.Check("domain: " + name, v); !err.empty()) return err;
  return {};
}

std::string Num(double v) { return FormatExact(v); }

}  // namespace

std::string DomainParams::Validate() const {
  // Each cell is a generator's world: its v_avg and steering range in the generator's ranges.
  const RangeTable<PathGenParams>& gen = PathGenParams::Ranges();
  if (std::string e = ListProblem("v_avg", v_avg, RangeOf(gen, &PathGenParams::v_avg_min)); !e.empty()) return e;
  if (std::string e = ListProblem("steering range", steer_deg, RangeOf(gen, &PathGenParams::steer_req_max_deg));
      !e.empty())
    return e;
  if (magnitudes.empty() || magnitudes.size() > 100) return "domain: the axis needs 1 to 100 magnitudes";
  for (double m : magnitudes)
    if (!std::isfinite(m)) return "domain: magnitude " + FormatExact(m) + " is not finite";
  if (axis.empty() && magnitudes.size() != 1) return "domain: without an axis, give one magnitude";
  if (std::string e = Range::Closed(1, 1000).Check("domain: tracks per cell", tracks_per_cell); !e.empty()) return e;
  EvalParams e;
  e.tracks = tracks_per_cell;
  e.first_seed = first_seed;
  if (std::string err = e.Validate(); !err.empty()) return "domain: " + err;
  return Range::Closed(1, 64).Check("domain: threads", threads);
}

Config DomainCellConfig(const Config& base, const DomainParams& p, double v_avg, double steer_deg, double magnitude) {
  Config cfg = base;
  cfg.path.v_avg_min = cfg.path.v_avg_max = v_avg;
  cfg.path.steer_req_max_deg = steer_deg;
  const std::string cell =
      "domain cell v_avg " + Num(v_avg) + ", steering " + Num(steer_deg) + (p.axis.empty() ? "" : ", " + p.axis + " " + Num(magnitude));
  try {
    if (!p.axis.empty()) ApplyOverride(p.axis + "=" + Num(magnitude), &cfg);
  } catch (const Error& e) {
    throw Error(cell + ": " + e.what());
  }
  if (const std::string err = cfg.Validate(); !err.empty()) throw Error(cell + ": " + err);
  return cfg;
}

DomainResult RunDomain(const Config& base, const std::vector<Entrant>& entrants, const DomainParams& p,
                       const std::function<void(const DomainCell&)>& progress) {
  if (const std::string err = p.Validate(); !err.empty()) throw Error(err);
  if (entrants.empty()) throw Error("domain: nothing to drive");
  DomainResult r;
  r.params = p;
  for (const Entrant& e : entrants) r.entrants.push_back(e.name);
  std::vector<Config> configs;
  for (double m : p.magnitudes)
    for (double s : p.steer_deg)
      for (double v : p.v_avg) {
        configs.push_back(DomainCellConfig(base, p, v, s, m));
        for (std::size_t e = 0; e < entrants.size(); ++e) r.cells.push_back(DomainCell{e, v, s, m, {}});
      }
  EvalParams tracks;
  tracks.tracks = p.tracks_per_cell;
  tracks.first_seed = p.first_seed;
  std::mutex mu;
  ParallelFor(r.cells.size(), p.threads, [&](std::size_t j, int) {
    DomainCell& cell = r.cells[j];
    const Config& cfg = configs[j / entrants.size()];
    PathFollowEnv env = MakeEnv(cfg);
    std::unique_ptr<Controller> driver = entrants[cell.entrant].make(cfg);
    cell.result = EvaluateOnSeeds(*driver, env, tracks, /*keep_log=*/false);
    cell.result.controller = entrants[cell.entrant].name;
    for (TrackResult& t : cell.result.tracks) t.path = Path{};  // the heat maps need none; the memory adds up
    if (progress) {
      std::lock_guard<std::mutex> lock(mu);
      progress(cell);
    }
  });
  return r;
}

std::vector<Entrant> DomainEntrants(const std::vector<std::string>& controllers,
                                    const std::vector<std::string>& policy_files, bool shield) {
  std::vector<Entrant> out;
  for (const std::string& name : controllers) {
    bool known = false;
    for (const ControllerEntry& e : ControllerRegistry())
      if (e.name == name) out.push_back({e.name, e.make}), known = true;
    if (!known) MakeController(name, Config{});  // throws, listing the known names
  }
  std::map<std::string, int> seen;
  for (const std::string& file : policy_files) {
    LoadLearnedController(file);  // fails early on a bad file
    const std::string folder = std::filesystem::path(file).parent_path().filename().string();
    std::string name = "policy:" + (folder.empty() ? std::string("policy") : folder);
    if (seen[name]++ > 0) name += "#" + std::to_string(seen[name]);
    out.push_back({name, [file](const Config& c) { return LoadLearnedController(file, c.policy); }});
    if (shield)
      out.push_back({name + "+shield", [file](const Config& c) { return MakeShieldedPolicy(file, c); }});
  }
  return out;
}

int ShieldShortfall(const DomainResult& r, const std::string& shielded, const std::string& fallback) {
  const auto find = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(r.entrants.begin(), r.entrants.end(), n) - r.entrants.begin());
  };
  const std::size_t s = find(shielded), f = find(fallback), n = r.entrants.size();
  if (s >= n || f >= n) return -1;
  int shortfall = 0;
  for (std::size_t c = 0; c + n <= r.cells.size(); c += n) {
    const EvalResult& sr = r.cells[c + s].result;
    const EvalResult& fr = r.cells[c + f].result;
    for (std::size_t t = 0; t < sr.tracks.size() && t < fr.tracks.size(); ++t)
      shortfall += fr.tracks[t].metrics.end_reason == EndReason::kPathCompleted &&
                   sr.tracks[t].metrics.end_reason != EndReason::kPathCompleted;
  }
  return shortfall;
}

std::string DomainCsv(const DomainResult& r) {
  const bool supervised = AnySupervised(r.cells, [](const DomainCell& c) -> const EvalResult& { return c.result; });
  std::string out = "controller,v_avg,steer_req_max_deg,axis,magnitude,tracks,completed,completion_pct,avg_cte,"
                    "avg_max_cte,worst_max_cte";
  out += supervised ? ",intervention_rate,handovers\n" : "\n";
  for (const DomainCell& c : r.cells) {
    const TrackMetrics& a = c.result.average;
    out += CsvField(r.entrants[c.entrant]) + "," + Num(c.v_avg) + "," + Num(c.steer_deg) + "," +
           CsvField(r.params.axis) + "," + Num(c.magnitude) + "," + std::to_string(c.result.tracks.size()) + "," +
           std::to_string(CompletedTracks(c.result)) + "," + FormatFixed(a.completion_pct, 3) + "," + FormatFixed(a.avg_cte, 6) + "," +
           FormatFixed(a.max_cte, 6) + "," + FormatFixed(WorstMaxCte(c.result), 6);
    if (supervised) {
      const SupervisionSummary sv = TotalSupervision(c.result);
      out += sv.active ? "," + FormatFixed(sv.intervention_rate(), 6) + "," + std::to_string(sv.handovers) : ",,";
    }
    out += "\n";
  }
  return out;
}

std::string DomainMarkdown(const DomainResult& r, const std::string& fallback) {
  const DomainParams& p = r.params;
  const std::size_t n = r.entrants.size();
  std::string out = "Operating domain: " + std::to_string(p.v_avg.size()) + " v_avg x " +
                    std::to_string(p.steer_deg.size()) + " steering ranges" +
                    (p.axis.empty() ? "" : " x " + std::to_string(p.magnitudes.size()) + " values of " + p.axis) +
                    ", " + std::to_string(p.tracks_per_cell) + " tracks per cell (seeds " +
                    std::to_string(p.first_seed) + " ...).\n\n";
  out += "| controller | cells fully completed | tracks completed | avg cte over completed cells [m] |\n";
  out += "|:---|---:|---:|---:|\n";
  for (std::size_t e = 0; e < n; ++e) {
    int full = 0, cells = 0, done = 0, tracks = 0;
    double cte = 0.0;
    for (const DomainCell& c : r.cells) {
      if (c.entrant != e) continue;
      ++cells;
      const int k = CompletedTracks(c.result);
      done += k;
      tracks += static_cast<int>(c.result.tracks.size());
      if (k == static_cast<int>(c.result.tracks.size())) ++full, cte += c.result.average.avg_cte;
    }
    out += "| " + r.entrants[e] + " | " + std::to_string(full) + "/" + std::to_string(cells) + " | " +
           std::to_string(done) + "/" + std::to_string(tracks) + " | " + (full > 0 ? FormatFixed(cte / full, 3) : "-") + " |\n";
  }
  for (const std::string& name : r.entrants) {
    if (name.size() < 7 || name.compare(name.size() - 7, 7, "+shield") != 0) continue;
    const int shortfall = ShieldShortfall(r, name, fallback);
    if (shortfall < 0) continue;
    out += "\n" + name + ": " + std::to_string(shortfall) + " tracks that " + fallback +
           " alone completes are not completed under the shield.\n";
  }
  return out;
}

void WriteDomain(const DomainResult& r, const std::string& fallback, const std::string& dir) {
  MakeDirs(dir + "/figures");
  WriteFileAtomic(dir + "/domain.csv", DomainCsv(r));
  const DomainParams& p = r.params;
  const std::size_t n = r.entrants.size(), nv = p.v_avg.size(), ns = p.steer_deg.size();
  std::vector<std::string> x_ticks, y_ticks;
  for (double v : p.v_avg) x_ticks.push_back(Num(v));
  for (double s : p.steer_deg) y_ticks.push_back(Num(s));
  double worst_cte = 0.0;
  for (const DomainCell& c : r.cells) worst_cte = std::max(worst_cte, c.result.average.avg_cte);
  for (std::size_t m = 0; m < p.magnitudes.size(); ++m) {
    const std::string world = p.axis.empty() ? "" : " (" + p.axis + " = " + Num(p.magnitudes[m]) + ")";
    HeatmapSpec completion, cte;
    completion.title = "tracks completed" + world;
    cte.title = "average cte [m]" + world;
    for (HeatmapSpec* h : {&completion, &cte}) {
      h->x_label = "v_avg [m/s]";
      h->y_label = "steering range [deg]";
      h->x_ticks = x_ticks;
      h->y_ticks = y_ticks;
    }
    completion.lo = 0.0;
    completion.hi = static_cast<double>(p.tracks_per_cell);
    completion.scale_label = "cells: tracks completed of " + std::to_string(p.tracks_per_cell);
    cte.lo = 0.0;
    cte.hi = std::max(worst_cte, 1e-3);
    cte.high_is_good = false;
    cte.scale_label = "cells: average cte over the cell's tracks [m], also of the tracks that ended early";
    for (std::size_t e = 0; e < n; ++e) {
      HeatmapPanel pc{r.entrants[e], {}, {}}, pe{r.entrants[e], {}, {}};
      for (std::size_t s = 0; s < ns; ++s) {
        pc.values.emplace_back(), pc.labels.emplace_back(), pe.values.emplace_back(), pe.labels.emplace_back();
        for (std::size_t v = 0; v < nv; ++v) {
          const DomainCell& c = r.cells[((m * ns + s) * nv + v) * n + e];
          const int done = CompletedTracks(c.result);
          pc.values.back().push_back(done);
          pc.labels.back().push_back(std::to_string(done));
          pe.values.back().push_back(c.result.average.avg_cte);
          pe.labels.back().push_back(FormatFixed(c.result.average.avg_cte, 2));
        }
      }
      completion.panels.push_back(pc);
      cte.panels.push_back(pe);
    }
    WriteFileAtomic(dir + "/figures/domain_completion_" + std::to_string(m + 1) + ".svg", HeatmapSvgFile(completion));
    WriteFileAtomic(dir + "/figures/domain_cte_" + std::to_string(m + 1) + ".svg", HeatmapSvgFile(cte));
  }
  WriteFileAtomic(dir + "/domain.md", DomainMarkdown(r, fallback));  // last: the folder is complete
}

void ClearDomain(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  RemoveRegularFile(dir + "/domain.md");
  RemoveRegularFile(dir + "/domain.csv");
  for (const fs::directory_entry& e : fs::directory_iterator(dir + "/figures", ec))
    if (e.path().filename().string().rfind("domain_", 0) == 0 && e.path().extension() == ".svg") RemoveRegularFile(e.path().string());
}

}  // namespace pf
