#include "study/robustness.h"

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "agent/adaptive_mpc.h"
#include "agent/policy.h"
#include "common/arithmetic.h"
#include "common/error.h"
#include "config/toml_file.h"
#include "common/io.h"
#include "config/controller_factory.h"
#include "control/shield.h"
#include "common/csv.h"
#include "report/colours.h"
#include "report/svg_plot.h"
#include "common/json_strict.h"

namespace pf {

namespace {

Condition Make(const std::string& name, const std::string& group, double magnitude,
               std::vector<std::string> overrides) {
  return Condition{name, group, magnitude, std::move(overrides)};
}

std::string Num(double v) { return FormatExact(v); }

}  // namespace

std::vector<Condition> DefaultConditions() {
  std::vector<Condition> c;
  c.push_back(Make("nominal", "nominal", 0.0, {}));
  for (double d : {0.1, 0.2, 0.3})
    c.push_back(Make("delay " + Num(d) + " s", "action_delay", d, {"perturb.action_delay=" + Num(d)}));
  for (double l : {0.1, 0.2, 0.3})
    c.push_back(Make("steering lag " + Num(l) + " s", "steer_lag", l, {"perturb.steer_lag=" + Num(l)}));
  for (double l : {0.1, 0.2, 0.3})
    c.push_back(Make("accel lag " + Num(l) + " s", "accel_lag", l, {"perturb.accel_lag=" + Num(l)}));
  for (double b : {0.5, 1.0, 2.0})
    c.push_back(Make("steering bias " + Num(b) + " deg", "steer_bias_deg", b, {"perturb.steer_bias_deg=" + Num(b)}));
  for (double n : {0.05, 0.1, 0.2})
    c.push_back(Make("pose noise " + Num(n) + " m", "pose_noise", n, {"perturb.pose_noise=" + Num(n)}));
  for (double n : {0.005, 0.01, 0.02})
    c.push_back(Make("heading noise " + Num(n) + " rad", "heading_noise", n, {"perturb.heading_noise=" + Num(n)}));
  for (double n : {0.1, 0.2, 0.5})
    c.push_back(Make("speed noise " + Num(n) + " m/s", "speed_noise", n, {"perturb.speed_noise=" + Num(n)}));
  for (double w : {0.9, 1.1, 1.2})
    c.push_back(Make("wheelbase x" + Num(w), "wheelbase_scale", w, {"perturb.wheelbase_scale=" + Num(w)}));
  // The dynamic car on paths whose reference speed asks for at most 50 % of
  // the road's grip (the paper's paths ask for up to ~60 m/s^2).
  for (double mu : {1.0, 0.6})
    c.push_back(Make("dynamic mu=" + Num(mu), "friction", mu,
                     {"vehicle.model=dynamic", "perturb.friction=" + Num(mu),
                      "path.max_lateral_accel=" + Num(0.5 * mu * 9.81)}));
  c.push_back(Make("realistic", "combined", 1.0,
                   {"perturb.action_delay=0.1", "perturb.pose_noise=0.1", "perturb.heading_noise=0.01",
                    "perturb.steer_lag=0.1", "perturb.wheelbase_scale=1.1"}));
  c.push_back(Make("autoware", "combined", 2.0,
                   {"perturb.action_delay=0.2", "perturb.steer_lag=0.27", "perturb.accel_lag=0.1",
                    "perturb.pose_noise=0.01"}));
  return c;
}

std::vector<Condition> LoadConditions(const std::string& file) {
  const toml::table root = ParseTomlFile(file);
  const toml::array* list = root["condition"].as_array();
  if (!list || list->empty()) throw Error(file + ": expected [[condition]] tables");
  std::vector<Condition> out;
  for (const toml::node& node : *list) {
    const std::string at = TomlWhere(file, node);
    const toml::table* t = node.as_table();
    if (!t) throw Error(at + ": a condition must be a table");
    Condition c;
    for (const auto& [key, value] : *t) {
      const std::string k(key.str());
      if (k == "name") {
        c.name = TomlString(file, value, "condition.name");
      } else if (k == "group") {
        c.group = TomlString(file, value, "condition.group");
      } else if (k == "magnitude") {
        c.magnitude = TomlNumber(file, value, "condition.magnitude");
      } else if (k == "set") {
        c.overrides = TomlStrings(file, value, "condition.set");
      } else {
        throw Error(TomlWhere(file, value) + ": unknown key 'condition." + k +
                    "' (a condition has name and group strings, a magnitude number and a set array of strings)");
      }
    }
    if (c.name.empty()) throw Error(at + ": a condition needs a name");
    if (c.group.empty()) c.group = c.name;
    for (const Condition& o : out)
      if (o.name == c.name) throw Error(at + ": condition '" + c.name + "' is defined twice");
    out.push_back(std::move(c));
  }
  return out;
}

Config ApplyCondition(const Config& base, const Condition& c) {
  Config cfg = base;
  try {
    for (const std::string& o : c.overrides) ApplyOverride(o, &cfg);
  } catch (const Error& e) {
    throw Error("condition '" + c.name + "': " + e.what());
  }
  if (const std::string err = cfg.Validate(); !err.empty()) throw Error("condition '" + c.name + "': " + err);
  return cfg;
}

namespace {

// The MPC's settings told the condition's actuator (mpc+model).
Config ToldTheActuator(const Config& c) {
  Config k = c;
  k.mpc.delay_compensation = c.perturb.action_delay;
  k.mpc.steer_lag = c.perturb.steer_lag;
  k.mpc.accel_lag = c.perturb.accel_lag;
  if (c.vehicle.model == "dynamic") {
    k.mpc.model = "dynamic";
    k.mpc.friction = c.perturb.friction;
  }
  return k;
}

}  // namespace

std::vector<Entrant> DefaultEntrants(const std::vector<std::string>& policy_files, bool shield) {
  std::vector<Entrant> out;
  for (const ControllerEntry& e : ControllerRegistry()) {
    out.push_back({e.name, e.make});
    // The controllers that can compensate a dead time, and where its value goes.
    double* (*delay_setting)(Config&) = nullptr;
    if (e.name == "stanley") delay_setting = [](Config& k) { return &k.stanley.delay_compensation; };
    if (e.name == "mpc") delay_setting = [](Config& k) { return &k.mpc.delay_compensation; };
    if (delay_setting)
      out.push_back({e.name + "+dc", [make = e.make, delay_setting](const Config& c) {
                       Config k = c;
                       *delay_setting(k) = c.perturb.action_delay;
                       return make(k);
                     }});
    // The MPC told the condition's whole actuator: its dead time and lags
    // (and, on the dynamic car, planning on the dynamic model with the
    // road's friction), as a production MPC is told its car's.
    if (e.name == "mpc") {
      out.push_back({"mpc+model", [make = e.make](const Config& c) { return make(ToldTheActuator(c)); }});
      // ... and planning from its Kalman filter, told the sensors' noise as
      // a localisation module reports its covariance (at least 1 cm,
      // 1 mrad, 1 cm/s: a filter is never told its sensors are perfect).
      out.push_back({"mpc+kf", [make = e.make](const Config& c) {
                       Config k = ToldTheActuator(c);
                       k.mpc.estimator = "kalman";
                       k.mpc.kalman.pose_sigma = std::max(c.perturb.pose_noise, 0.01);
                       k.mpc.kalman.heading_sigma = std::max(c.perturb.heading_noise, 0.001);
                       k.mpc.kalman.speed_sigma = std::max(c.perturb.speed_noise, 0.01);
                       return make(k);
                     }});
    }
  }
  std::map<std::string, int> seen;
  for (const std::string& file : policy_files) {
    LoadLearnedController(file);  // fails early on a bad file
    const std::string folder = std::filesystem::path(file).parent_path().filename().string();
    std::string name = "policy:" + (folder.empty() ? std::string("policy") : folder);
    if (seen[name]++ > 0) name += "#" + std::to_string(seen[name]);
    out.push_back({name, [file](const Config& c) { return LoadLearnedController(file, c.policy); }});
    out.push_back({name + "+dc", [file](const Config& c) {
                     PolicyParams dc = c.policy;
                     dc.delay_compensation = c.perturb.action_delay;
                     return LoadLearnedController(file, dc);
                   }});
    if (shield)
      out.push_back({name + "+shield", [file](const Config& c) { return MakeShieldedPolicy(file, c); }});
  }
  return out;
}

RobustnessResult RunRobustness(const Config& base, const std::vector<Condition>& conditions,
                               const std::vector<Entrant>& entrants, const EvalParams& tracks, int threads,
                               const std::function<void(const RobustnessRow&)>& progress,
                               const std::vector<NamedPath>& paths) {
  if (paths.empty())
    if (const std::string err = tracks.Validate(); !err.empty()) throw Error(err);
  RobustnessResult r;
  r.conditions = conditions;
  r.tracks = tracks;
  for (const NamedPath& p : paths) r.paths.push_back(p.name);
  for (const Entrant& e : entrants) r.entrants.push_back(e.name);
  std::vector<Config> configs;
  for (const Condition& c : conditions) configs.push_back(ApplyCondition(base, c));

  const std::size_t jobs = conditions.size() * entrants.size();
  r.rows.resize(jobs);
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  std::string first_error;
  auto work = [&] {
    for (std::size_t j; (j = next.fetch_add(1)) < jobs;) {
      const std::size_t ci = j / entrants.size(), ei = j % entrants.size();
      try {
        PathFollowEnv env = MakeEnv(configs[ci]);
        std::unique_ptr<Controller> controller = entrants[ei].make(configs[ci]);
        RobustnessRow row{entrants[ei].name, ci,
                          paths.empty() ? EvaluateOnSeeds(*controller, env, tracks, /*keep_log=*/false)
                                        : EvaluateOnPaths(*controller, env, paths, /*keep_log=*/false)};
        row.result.controller = entrants[ei].name;
        std::lock_guard<std::mutex> lock(mu);
        r.rows[j] = std::move(row);
        if (progress) progress(r.rows[j]);
      } catch (const Error& e) {
        std::lock_guard<std::mutex> lock(mu);
        if (first_error.empty()) first_error = e.what();
        next = jobs;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (!first_error.empty()) throw Error(first_error);
  return r;
}

std::string RobustnessCsv(const RobustnessResult& r) {
  // Shielded entrants add two columns (empty for the others); without one
  // the file is as before.
  const bool supervised =
      AnySupervised(r.rows, [](const RobustnessRow& row) -> const EvalResult& { return row.result; });
  std::string out =
      "controller,condition,group,magnitude,tracks,completed,completion_pct,avg_cte,avg_max_cte,worst_max_cte,"
      "avg_abs_dv,avg_max_abs_dv,avg_reward";
  out += supervised ? ",intervention_rate,handovers\n" : "\n";
  for (const RobustnessRow& row : r.rows) {
    const Condition& c = r.conditions[row.condition];
    const TrackMetrics& a = row.result.average;
    out += CsvField(row.entrant) + "," + CsvField(c.name) + "," + CsvField(c.group) + "," + FormatExact(c.magnitude) +
           "," + std::to_string(row.result.tracks.size()) + "," + std::to_string(CompletedTracks(row.result)) + "," +
           FormatFixed(a.completion_pct, 3) + "," + FormatFixed(a.avg_cte, 6) + "," + FormatFixed(a.max_cte, 6) + "," +
           FormatFixed(WorstMaxCte(row.result), 6) + "," + FormatFixed(a.avg_abs_dv, 6) + "," + FormatFixed(a.max_abs_dv, 6) + "," +
           FormatFixed(a.avg_reward, 6);
    if (supervised) {
      const SupervisionSummary sv = TotalSupervision(row.result);
      out += sv.active ? "," + FormatFixed(sv.intervention_rate(), 6) + "," + std::to_string(sv.handovers) : ",,";
    }
    out += "\n";
  }
  return out;
}

std::string RobustnessJson(const RobustnessResult& r) {
  nlohmann::ordered_json j;
  if (r.paths.empty()) {
    j["tracks"] = r.tracks.tracks;
    j["first_seed"] = r.tracks.first_seed;
  } else {
    j["tracks"] = r.paths.size();
    j["paths"] = r.paths;
  }
  if (!r.provenance_json.empty()) j["provenance"] = nlohmann::ordered_json::parse(r.provenance_json);
  j["arithmetic"] = nlohmann::ordered_json::parse(ArithmeticJson(ThisBuildArithmetic()));
  j["controllers"] = r.entrants;
  nlohmann::ordered_json conds = nlohmann::ordered_json::array();
  for (const Condition& c : r.conditions)
    conds.push_back({{"name", c.name}, {"group", c.group}, {"magnitude", c.magnitude}, {"set", c.overrides}});
  j["conditions"] = conds;
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (const RobustnessRow& row : r.rows) {
    const TrackMetrics& a = row.result.average;
    nlohmann::ordered_json per_track = nlohmann::ordered_json::array();
    for (const TrackResult& t : row.result.tracks) {
      nlohmann::ordered_json e;
      if (t.name.empty())
        e["seed"] = t.metrics.seed;
      else
        e["path"] = t.name;
      e["completed"] = t.metrics.end_reason == EndReason::kPathCompleted;
      e["completion_pct"] = t.metrics.completion_pct;
      e["avg_cte"] = t.metrics.avg_cte;
      e["max_cte"] = t.metrics.max_cte;
      e["end_reason"] = EndReasonName(t.metrics.end_reason);
      per_track.push_back(e);
    }
    rows.push_back({{"controller", row.entrant},
                    {"condition", r.conditions[row.condition].name},
                    {"completed", CompletedTracks(row.result)},
                    {"completion_pct", a.completion_pct},
                    {"avg_cte", a.avg_cte},
                    {"avg_max_cte", a.max_cte},
                    {"worst_max_cte", WorstMaxCte(row.result)},
                    {"avg_abs_dv", a.avg_abs_dv},
                    {"avg_max_abs_dv", a.max_abs_dv},
                    {"avg_reward", a.avg_reward},
                    {"tracks", per_track}});
    if (const SupervisionSummary sv = TotalSupervision(row.result); sv.active) {
      rows.back()["intervention_rate"] = sv.intervention_rate();
      rows.back()["handovers"] = sv.handovers;
    }
  }
  j["results"] = rows;
  return DumpJson(j, 2) + "\n";
}

std::string RobustnessMarkdown(const RobustnessResult& r) {
  const std::size_t n = r.entrants.size();
  std::string on =
      std::to_string(r.tracks.tracks) + (r.tracks.tracks == 1 ? " test track (seed " : " test tracks (seeds ") + std::to_string(r.tracks.first_seed) + " ...)";
  if (!r.paths.empty()) {
    on = std::to_string(r.paths.size()) + (r.paths.size() == 1 ? " path (" : " paths (");
    for (std::size_t i = 0; i < r.paths.size() && i < 5; ++i) on += (i ? ", " : "") + r.paths[i];
    on += r.paths.size() > 5 ? ", …)" : ")";
  }
  std::string out = "Tracks completed and average cte [m] on " + on + "; " +
                    "\"+dc\": dead-time compensation with the condition's nominal delay; \"+model\": the MPC told the "
                    "condition's dead time and lags (on the dynamic car: the dynamic model); \"+kf\": that MPC planning from its "
                    "Kalman filter, told the sensors' noise.\n\n| Condition |";
  for (const std::string& e : r.entrants) out += " " + e + " |";
  out += "\n|:---|";
  for (std::size_t i = 0; i < n; ++i) out += "---:|";
  out += "\n";
  for (std::size_t ci = 0; ci < r.conditions.size(); ++ci) {
    out += "| " + r.conditions[ci].name + " |";
    int best = -1;
    double best_cte = 0.0;
    for (std::size_t ei = 0; ei < n; ++ei) {
      const EvalResult& e = r.rows[ci * n + ei].result;
      const int done = CompletedTracks(e);
      if (done > best || (done == best && e.average.avg_cte < best_cte)) best = done, best_cte = e.average.avg_cte;
    }
    for (std::size_t ei = 0; ei < n; ++ei) {
      const EvalResult& e = r.rows[ci * n + ei].result;
      const int done = CompletedTracks(e);
      const std::string cell = std::to_string(done) + "/" + std::to_string(e.tracks.size()) + " · " +
                               FormatFixed(e.average.avg_cte, 3);
      const bool is_best = done == best && e.average.avg_cte == best_cte;
      out += " " + (is_best ? "**" + cell + "**" : cell) + " |";
    }
    out += "\n";
  }
  out += "\nBold: the most tracks completed, then the lowest average cte, per condition.\n";
  return out;
}

namespace {

// The axis label of a group of the built-in grid (its own name otherwise).
std::string AxisLabel(const std::string& group) {
  static const std::map<std::string, std::string> labels = {
      {"action_delay", "dead time [s]"},          {"steer_lag", "steering lag time constant [s]"},
      {"accel_lag", "acceleration lag time constant [s]"}, {"steer_bias_deg", "steering misalignment [deg]"},
      {"pose_noise", "pose noise sigma [m]"},     {"heading_noise", "heading noise sigma [rad]"},
      {"speed_noise", "speed noise sigma [m/s]"}, {"wheelbase_scale", "true / nominal wheelbase"},
      {"friction", "road friction mu"}};
  const auto it = labels.find(group);
  return it == labels.end() ? group : it->second;
}

// Where the paper's world sits on a group's axis (no perturbation).
double NominalMagnitude(const std::string& group) { return group == "wheelbase_scale" ? 1.0 : 0.0; }

}  // namespace

void WriteRobustness(const RobustnessResult& r, const std::string& dir) {
  MakeDirs(dir + "/figures");
  WriteFileAtomic(dir + "/robustness.csv", RobustnessCsv(r));
  WriteFileAtomic(dir + "/robustness.md", RobustnessMarkdown(r));
  const std::size_t n = r.entrants.size();
  std::size_t nominal = r.conditions.size();
  for (std::size_t ci = 0; ci < r.conditions.size(); ++ci)
    if (r.conditions[ci].group == "nominal") nominal = ci;
  std::vector<std::string> groups;
  for (const Condition& c : r.conditions)
    if (c.group != "nominal" && c.group != "combined" &&
        c.group != "friction" && std::find(groups.begin(), groups.end(), c.group) == groups.end())
      groups.push_back(c.group);
  ControllerColours colours;  // each entrant's colour, as in the report's other figures
  for (const std::string& g : groups) {
    PlotSpec completion{"tracks completed: " + AxisLabel(g), AxisLabel(g), "completed [%]", {}, {}, 760, 300};
    PlotSpec cte{"average cte: " + AxisLabel(g), AxisLabel(g), "avg cte [m]", {}, {}, 760, 300};
    completion.legend_outside = cte.legend_outside = true;
    completion.y_lo = 0.0;
    completion.y_hi = 100.0;
    for (std::size_t ei = 0; ei < n; ++ei) {
      Series sc{r.entrants[ei], {}, {}, colours.Of(r.entrants[ei])};
      Series se{r.entrants[ei], {}, {}, colours.Of(r.entrants[ei])};
      sc.dashed = se.dashed =
          r.entrants[ei].find("+dc") != std::string::npos || r.entrants[ei].find("+model") != std::string::npos ||
          r.entrants[ei].find("+kf") != std::string::npos;
      auto add = [&](std::size_t ci, double x) {
        const EvalResult& e = r.rows[ci * n + ei].result;
        sc.x.push_back(x);
        sc.y.push_back(100.0 * CompletedTracks(e) / static_cast<double>(e.tracks.size()));
        se.x.push_back(x);
        se.y.push_back(e.average.avg_cte);
      };
      std::vector<std::pair<double, std::size_t>> points;
      if (nominal < r.conditions.size()) points.push_back({NominalMagnitude(g), nominal});
      for (std::size_t ci = 0; ci < r.conditions.size(); ++ci)
        if (r.conditions[ci].group == g) points.push_back({r.conditions[ci].magnitude, ci});
      std::stable_sort(points.begin(), points.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      for (const auto& [x, ci] : points) add(ci, x);
      completion.series.push_back(sc);
      cte.series.push_back(se);
    }
    WriteFileAtomic(dir + "/figures/robustness_" + g + "_completion.svg", SvgFile(completion));
    WriteFileAtomic(dir + "/figures/robustness_" + g + "_cte.svg", SvgFile(cte));
  }
  WriteFileAtomic(dir + "/robustness.json", RobustnessJson(r));  // last: the folder is complete
}

void ClearRobustness(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  RemoveRegularFile(dir + "/robustness.json");
  RemoveRegularFile(dir + "/robustness.csv");
  RemoveRegularFile(dir + "/robustness.md");
  for (const fs::directory_entry& e : fs::directory_iterator(dir + "/figures", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("robustness_", 0) == 0 && e.path().extension() == ".svg") RemoveRegularFile(e.path().string());
  }
}

}  // namespace pf
