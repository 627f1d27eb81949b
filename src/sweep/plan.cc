#include "sweep/plan.h"

#include <algorithm>
#include <filesystem>
#include <set>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/io.h"
#include "config/config.h"
#include "config/toml_file.h"
#include "common/json_strict.h"

namespace pf {

namespace {

std::vector<std::pair<std::string, std::vector<std::string>>> GridCombinations(
    const std::vector<std::pair<std::string, std::vector<std::string>>>& grid) {
  // Each combination: (name, overrides). The first key varies slowest.
  std::vector<std::pair<std::string, std::vector<std::string>>> out{{"", {}}};
  for (const auto& [key, values] : grid) {
    const std::string tail = key.substr(key.rfind('.') + 1);
    std::vector<std::pair<std::string, std::vector<std::string>>> next;
    for (const auto& [name, overrides] : out)
      for (const std::string& v : values) {
        std::vector<std::string> o = overrides;
        o.push_back(key + "=" + v);
        next.push_back({name + (name.empty() ? "" : "-") + tail + "=" + v, o});
      }
    out = std::move(next);
  }
  return out;
}

// Whether two config texts hold the same settings (each loaded over the
// defaults); a text that no longer loads is another config.
bool SameSettings(const std::string& a, const std::string& b, const std::string& where) {
  Config ca, cb;
  try {
    LoadConfigText(a, where, &ca);
    LoadConfigText(b, where, &cb);
  } catch (const Error&) {
    return false;
  }
  return ConfigToToml(ca) == ConfigToToml(cb);
}

std::string MetaFile(const std::string& dir, const std::string& name) { return SweepMetaDir(dir) + "/" + name; }
std::string ConfigFile(const std::string& dir, const SweepRun& run) {
  return MetaFile(dir, "configs/" + run.name + ".toml");
}
nlohmann::ordered_json PlanJson(const SweepPlan& plan) {
  nlohmann::ordered_json j;
  j["name"] = plan.name;
  j["settings"] = plan.settings;
  j["steps"] = {{"eval_last", plan.steps.eval_last},
                {"validation_tracks", plan.steps.validation_tracks},
                {"robustness", plan.steps.robustness},
                {"robustness_conditions", plan.steps.robustness_conditions}};
  j["slurm"] = {{"time", plan.slurm.time},
                {"partition", plan.slurm.partition},
                {"cpus_per_task", plan.slurm.cpus_per_task},
                {"mem", plan.slurm.mem},
                {"max_parallel", plan.slurm.max_parallel},
                {"signal_seconds", plan.slurm.signal_seconds},
                {"extra", plan.slurm.extra}};
  nlohmann::ordered_json runs = nlohmann::ordered_json::array();
  for (const SweepRun& r : plan.runs)
    runs.push_back({{"name", r.name},
                    {"setting", r.setting},
                    {"seed", r.seed},
                    {"overrides", r.overrides},
                    {"total_episodes", r.total_episodes}});
  j["runs"] = runs;
  return j;
}
}  // namespace

SweepPlan ExpandSweep(const SweepSpec& spec) {
  // The seeds set train.seed: a second source of it would be overridden
  // silently (the seeds come last), so it is refused.
  auto sets_seed = [](const std::string& override_text) { return override_text.rfind("train.seed=", 0) == 0; };
  for (const auto& [key, values] : spec.grid)
    if (key == "train.seed")
      throw Error(spec.file + ": grid.train.seed: the training seeds are set by seeds = [...], not by the grid");
  for (const std::string& o : spec.common)
    if (sets_seed(o)) throw Error(spec.file + ": set: " + o + ": the training seeds are set by seeds = [...]");
  for (const SweepSetting& s : spec.settings)
    for (const std::string& o : s.overrides)
      if (sets_seed(o))
        throw Error(spec.file + ": setting '" + s.name + "': " + o + ": the training seeds are set by seeds = [...]");
  // Counted before anything is expanded: a grid of a million runs is an
  // error at once, not minutes of expansion.
  std::uint64_t runs = std::max<std::size_t>(spec.settings.size(), 1) * spec.seeds.size();
  for (const auto& [key, values] : spec.grid) {
    if (runs > kMaxSweepRuns) break;
    runs *= values.size();  // <= 10^4 x a file's length: no overflow
  }
  if (runs > kMaxSweepRuns)
    throw Error(spec.file + ": the sweep has more than " + std::to_string(kMaxSweepRuns) +
                " runs (settings x grid combinations x seeds); split it into several sweeps");
  SweepPlan plan;
  plan.name = spec.name;
  plan.steps = spec.steps;
  plan.slurm = spec.slurm;
  std::vector<SweepSetting> settings = spec.settings;
  if (settings.empty()) settings.push_back({"default", {}});
  const bool implicit_setting = spec.settings.empty();
  std::vector<SweepSetting> expanded;
  for (const SweepSetting& s : settings)
    for (const auto& [grid_name, grid_overrides] : GridCombinations(spec.grid)) {
      SweepSetting e;
      e.name = grid_name.empty() ? s.name : implicit_setting ? grid_name : s.name + "-" + grid_name;
      if (!IsSafeSweepName(e.name))
        throw Error(spec.file + ": setting name '" + e.name + "' (from the grid) is not a folder name");
      e.overrides = s.overrides;
      e.overrides.insert(e.overrides.end(), grid_overrides.begin(), grid_overrides.end());
      expanded.push_back(std::move(e));
    }
  std::set<std::string> names;
  for (const SweepSetting& s : expanded) {
    plan.settings.push_back(s.name);
    for (std::uint64_t seed : spec.seeds) {
      SweepRun run;
      run.setting = s.name;
      run.seed = seed;
      run.name = s.name + "_s" + std::to_string(seed);
      run.overrides = spec.common;
      run.overrides.insert(run.overrides.end(), s.overrides.begin(), s.overrides.end());
      run.overrides.push_back("train.seed=" + std::to_string(seed));
      Config cfg;
      try {
        cfg = ResolveConfig(spec.base_config, run.overrides);
      } catch (const Error& e) {
        throw Error(spec.file + ": setting '" + s.name + "', seed " + std::to_string(seed) + ": " + e.what());
      }
      run.config_toml = ConfigToToml(cfg);
      run.total_episodes = cfg.train.epochs * cfg.train.episodes_per_epoch;
      if (!names.insert(run.name).second) throw Error(spec.file + ": two runs are named " + run.name);
      plan.runs.push_back(std::move(run));
    }
  }
  return plan;
}

std::string SweepMetaDir(const std::string& dir) { return dir + "/_sweep"; }
std::string SweepRunDir(const std::string& dir, const SweepRun& run) { return dir + "/" + run.name; }
std::string SweepLogFile(const std::string& dir, const SweepRun& run) { return MetaFile(dir, "logs/" + run.name + ".log"); }
bool IsSweepFolder(const std::string& dir) { return FileExists(MetaFile(dir, "plan.json")); }

void WritePlan(const SweepPlan& plan, const std::string& sweep_file_text, const std::string& dir) {
  const std::string plan_text = DumpJson(PlanJson(plan), 2) + "\n";
  const std::string plan_file = MetaFile(dir, "plan.json");
  if (FileExists(plan_file)) {
    const SweepPlan old = LoadPlan(dir);
    // The Slurm settings may change between submissions (a longer time
    // limit); the runs and their steps may not.
    nlohmann::ordered_json old_runs = PlanJson(old), new_runs = PlanJson(plan);
    old_runs.erase("slurm");
    new_runs.erase("slurm");
    if (old_runs != new_runs) {
      std::string what = "the list of runs or their steps differ";
      for (const SweepRun& r : plan.runs) {
        bool found = false;
        for (const SweepRun& o : old.runs) found = found || o.name == r.name;
        if (!found) what = "run " + r.name + " is new";
      }
      throw Error(dir + " holds another sweep (" + what + "); choose another --out");
    }
    // The configs are compared as settings, not as text: a plan saved by an
    // earlier version (a setting added since, a section renamed) holds the
    // same config in other words.
    for (const SweepRun& r : plan.runs)
      if (FindRun(old, r.name).config_toml != r.config_toml &&
          !SameSettings(FindRun(old, r.name).config_toml, r.config_toml, dir + "/_sweep/plan.json"))
        throw Error(dir + " holds another sweep (run " + r.name + " has another config); choose another --out");
    if (ReadFile(plan_file) != plan_text) WriteFileAtomic(plan_file, plan_text);
    return;
  }
  // A new plan never adopts a run folder that is already there: its training
  // would be resumed (or taken as done) under another sweep's name.
  for (const SweepRun& r : plan.runs)
    if (FileExists(SweepRunDir(dir, r)))
      throw Error(SweepRunDir(dir, r) + " already exists and is not part of a sweep plan there; choose another --out");
  MakeDirs(MetaFile(dir, "configs"));
  MakeDirs(MetaFile(dir, "logs"));
  MakeDirs(MetaFile(dir, "state"));
  for (const SweepRun& r : plan.runs) WriteFileAtomic(ConfigFile(dir, r), r.config_toml);
  WriteFileAtomic(MetaFile(dir, "sweep.toml"), sweep_file_text);
  WriteFileAtomic(plan_file, plan_text);  // last: a folder with plan.json is complete
}

SweepPlan LoadPlan(const std::string& dir) {
  const std::string file = MetaFile(dir, "plan.json");
  if (!FileExists(file)) throw Error(dir + ": not a sweep folder (no _sweep/plan.json)");
  SweepPlan plan;
  try {
    const nlohmann::json j = nlohmann::json::parse(ReadFile(file));
    plan.name = j.at("name").get<std::string>();
    plan.settings = j.at("settings").get<std::vector<std::string>>();
    const auto& st = j.at("steps");
    plan.steps.eval_last = st.at("eval_last").get<bool>();
    plan.steps.validation_tracks = st.at("validation_tracks").get<int>();
    plan.steps.robustness = st.at("robustness").get<bool>();
    plan.steps.robustness_conditions = st.at("robustness_conditions").get<std::string>();
    const auto& sl = j.at("slurm");
    plan.slurm.time = sl.at("time").get<std::string>();
    plan.slurm.partition = sl.at("partition").get<std::string>();
    plan.slurm.cpus_per_task = sl.at("cpus_per_task").get<int>();
    plan.slurm.mem = sl.at("mem").get<std::string>();
    plan.slurm.max_parallel = sl.at("max_parallel").get<int>();
    plan.slurm.signal_seconds = sl.at("signal_seconds").get<int>();
    plan.slurm.extra = sl.at("extra").get<std::vector<std::string>>();
    for (const auto& r : j.at("runs")) {
      SweepRun run;
      run.name = r.at("name").get<std::string>();
      run.setting = r.at("setting").get<std::string>();
      run.seed = r.at("seed").get<std::uint64_t>();
      run.overrides = r.at("overrides").get<std::vector<std::string>>();
      run.total_episodes = r.at("total_episodes").get<int>();
      if (!IsSafeSweepName(run.name)) throw Error(file + ": run name '" + run.name + "' is not a folder name");
      plan.runs.push_back(std::move(run));
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(file + ": not a sweep plan: " + e.what());
  }
  if (const std::string err = plan.slurm.Validate(); !err.empty()) throw Error(file + ": " + err);
  if (const std::string err = plan.steps.Validate(); !err.empty()) throw Error(file + ": " + err);
  for (SweepRun& r : plan.runs) r.config_toml = ReadFile(ConfigFile(dir, r));
  return plan;
}

const SweepRun& FindRun(const SweepPlan& plan, const std::string& name) {
  for (const SweepRun& r : plan.runs)
    if (r.name == name) return r;
  throw Error("sweep " + plan.name + ": no run named '" + name + "'");
}

}  // namespace pf
