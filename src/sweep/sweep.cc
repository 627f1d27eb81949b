#include "sweep/sweep.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "train/trainer.h"
#include "common/error.h"
#include "common/io.h"
#include "config/config.h"
#include "common/range_check.h"
#include "config/toml_file.h"

namespace pf {

namespace {

namespace fs = std::filesystem;

// A grid value as override text: what --set would be given.
std::string OverrideText(const std::string& file, const toml::node& n, const std::string& key) {
  if (n.is_string()) return n.as_string()->get();
  if (n.is_integer()) return std::to_string(n.as_integer()->get());
  if (n.is_boolean()) return n.as_boolean()->get() ? "true" : "false";
  if (n.is_floating_point()) return FormatExact(TomlNumber(file, n, key));
  TomlWrongType(file, n, key, "numbers, strings or booleans");
}

// The runs' validation tracks (0: none), checked where they are read and by
// SweepSteps::Validate.
Range ValidationTracksRange() { return Range::Closed(0, 10000); }

// Run names become folder names: letters, digits and . _ = + - only.
bool IsSafeName(const std::string& s) {
  if (s.empty() || s[0] == '.' || s[0] == '_') return false;
  for (char c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '=' && c != '+' && c != '-')
      return false;
  return true;
}

void ReadSteps(const std::string& file, const toml::table& t, SweepSteps* steps, const fs::path& folder) {
  for (const auto& [key, value] : t) {
    const std::string k(key.str());
    if (k == "eval_last") {
      steps->eval_last = TomlBool(file, value, "run.eval_last");
    } else if (k == "validation_tracks") {
      steps->validation_tracks = TomlInt(file, value, "run.validation_tracks");
      if (const std::string err = ValidationTracksRange().Check("run.validation_tracks", steps->validation_tracks);
          !err.empty())
        throw Error(TomlWhere(file, value) + ": " + err);
    } else if (k == "robustness") {
      steps->robustness = TomlBool(file, value, "run.robustness");
    } else if (k == "robustness_conditions") {
      const std::string c = TomlString(file, value, "run.robustness_conditions");
      steps->robustness_conditions = c.empty() ? c : fs::absolute(folder / c).lexically_normal().string();
    } else {
      throw Error(TomlWhere(file, value) + ": unknown key 'run." + k +
                  "' (known: eval_last, validation_tracks, robustness, robustness_conditions)");
    }
  }
}

void ReadSlurm(const std::string& file, const toml::table& t, SlurmOptions* s) {
  for (const auto& [key, value] : t) {
    const std::string k(key.str());
    if (k == "time") {
      s->time = TomlString(file, value, "slurm.time");
    } else if (k == "partition") {
      s->partition = TomlString(file, value, "slurm.partition");
    } else if (k == "mem") {
      s->mem = TomlString(file, value, "slurm.mem");
    } else if (k == "cpus_per_task") {
      s->cpus_per_task = TomlInt(file, value, "slurm.cpus_per_task");
    } else if (k == "max_parallel") {
      s->max_parallel = TomlInt(file, value, "slurm.max_parallel");
    } else if (k == "signal_seconds") {
      s->signal_seconds = TomlInt(file, value, "slurm.signal_seconds");
    } else if (k == "extra") {
      s->extra = TomlStrings(file, value, "slurm.extra");
    } else {
      throw Error(TomlWhere(file, value) + ": unknown key 'slurm." + k +
                  "' (known: time, partition, cpus_per_task, mem, max_parallel, signal_seconds, extra)");
    }
  }
  if (const std::string err = s->Validate(); !err.empty()) throw Error(TomlWhere(file, t) + ": [slurm]: " + err);
}

// A time limit as sbatch takes it: minutes, MM:SS, HH:MM:SS or D-HH[:MM[:SS]].
bool IsSlurmTime(const std::string& t) {
  if (t.empty() || t.size() > 12) return false;  // short enough for std::stol
  int colons = 0, dashes = 0;
  for (char c : t) {
    if (c == ':') ++colons;
    else if (c == '-') ++dashes;
    else if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  }
  if (t.front() == ':' || t.front() == '-' || t.back() == ':' || t.back() == '-') return false;
  if (t.find("::") != std::string::npos || t.find(":-") != std::string::npos || t.find("-:") != std::string::npos)
    return false;
  return dashes <= 1 && colons <= 2 && (dashes == 0 || t.find(':') == std::string::npos || t.find(':') > t.find('-'));
}

// Seconds of a valid Slurm time limit (IsSlurmTime): M, M:S, H:M:S, D-H, D-H:M, D-H:M:S.
long SlurmTimeSeconds(const std::string& t) {
  long days = 0;
  std::string rest = t;
  const std::size_t dash = t.find('-');
  if (dash != std::string::npos) {
    days = std::stol(t.substr(0, dash));
    rest = t.substr(dash + 1);
  }
  std::vector<long> parts;
  std::size_t start = 0;
  for (std::size_t colon; (colon = rest.find(':', start)) != std::string::npos; start = colon + 1)
    parts.push_back(std::stol(rest.substr(start, colon - start)));
  parts.push_back(std::stol(rest.substr(start)));
  long seconds = 0;
  if (dash != std::string::npos) {  // D-H[:M[:S]]
    const long unit[] = {3600, 60, 1};
    for (std::size_t i = 0; i < parts.size(); ++i) seconds += parts[i] * unit[i];
  } else if (parts.size() == 1) {  // M
    seconds = parts[0] * 60;
  } else if (parts.size() == 2) {  // M:S
    seconds = parts[0] * 60 + parts[1];
  } else {  // H:M:S
    seconds = parts[0] * 3600 + parts[1] * 60 + parts[2];
  }
  return days * 86400 + seconds;
}

bool IsSbatchWord(const std::string& s) {
  for (char c : s)
    if (c == '\n' || c == '\r' || c == '\'' || c == '"' || c == '\\' || c == '`' || c == '$') return false;
  return true;
}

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

std::string MetaFile(const std::string& dir, const std::string& name) { return SweepMetaDir(dir) + "/" + name; }
std::string ConfigFile(const std::string& dir, const SweepRun& run) {
  return MetaFile(dir, "configs/" + run.name + ".toml");
}
std::string StateFile(const std::string& dir, const SweepRun& run, const char* what) {
  return MetaFile(dir, "state/" + run.name + "." + what);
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

std::string SweepSteps::Validate() const {
  if (std::string err = ValidationTracksRange().Check("run.validation_tracks", validation_tracks); !err.empty())
    return err;
  if (!robustness_conditions.empty() && !robustness) return "run.robustness_conditions needs run.robustness = true";
  return {};
}

std::string SlurmOptions::Validate() const {
  if (!IsSlurmTime(time)) return "slurm.time '" + time + "' is not a time limit (minutes, HH:MM:SS or D-HH:MM:SS)";
  if (SlurmTimeSeconds(time) <= 0) return "slurm.time '" + time + "' must be positive";
  if (signal_seconds >= SlurmTimeSeconds(time))
    return "slurm.signal_seconds (" + std::to_string(signal_seconds) + ") must be less than the time limit " + time;
  for (const std::string& err : {Range::Closed(1, 1024).Check("slurm.cpus_per_task", cpus_per_task),
                                 Range::AtLeast(0).Check("slurm.max_parallel", max_parallel),
                                 Range::Closed(0, 65535).Check("slurm.signal_seconds", signal_seconds)})
    if (!err.empty()) return err;
  for (const std::string* s : {&partition, &mem})
    if (!IsSbatchWord(*s) || s->find(' ') != std::string::npos) return "slurm: '" + *s + "' cannot be an sbatch value";
  for (const std::string& e : extra)
    if (!IsSbatchWord(e) || e.rfind("--", 0) != 0) return "slurm.extra: '" + e + "' is not an sbatch option (--name=value)";
  return {};
}

SweepSpec LoadSweepFile(const std::string& file) {
  const toml::table root = ParseTomlFile(file);
  const fs::path folder = fs::absolute(fs::path(file)).parent_path();
  SweepSpec spec;
  spec.file = file;
  spec.name = fs::path(file).stem().string();
  bool have_seeds = false;
  for (const auto& [key, value] : root) {
    const std::string k(key.str());
    if (k == "name") {
      spec.name = TomlString(file, value, "name");
    } else if (k == "base_config") {
      const std::string c = TomlString(file, value, "base_config");
      if (!c.empty()) {
        spec.base_config = fs::absolute(folder / c).lexically_normal().string();
        if (!FileExists(spec.base_config)) throw Error(TomlWhere(file, value) + ": base_config " + spec.base_config + " does not exist");
      }
    } else if (k == "set") {
      spec.common = TomlStrings(file, value, "set");
    } else if (k == "seeds") {
      if (!value.is_array() || value.as_array()->empty())
        throw Error(TomlWhere(file, value) + ": seeds must be a non-empty array of integers");
      for (const toml::node& s : *value.as_array()) {
        const std::uint64_t seed = TomlUnsigned(file, s, "seeds entry");
        if (const std::string err = RangeOf(TrainParams::Ranges(), &TrainParams::seed).Check("seeds entry", seed);
            !err.empty())
          throw Error(TomlWhere(file, s) + ": " + err + " (a train.seed)");
        for (std::uint64_t o : spec.seeds)
          if (o == seed) throw Error(TomlWhere(file, s) + ": seed " + std::to_string(seed) + " is listed twice");
        spec.seeds.push_back(seed);
      }
      have_seeds = true;
    } else if (k == "setting") {
      if (!value.is_array_of_tables()) throw Error(TomlWhere(file, value) + ": settings are [[setting]] tables");
      for (const toml::node& n : *value.as_array()) {
        SweepSetting s;
        for (const auto& [sk, sv] : *n.as_table()) {
          const std::string skey(sk.str());
          if (skey == "name") s.name = TomlString(file, sv, "setting.name");
          else if (skey == "set") s.overrides = TomlStrings(file, sv, "setting.set");
          else throw Error(TomlWhere(file, sv) + ": unknown key 'setting." + skey + "' (known: name, set)");
        }
        if (!IsSafeName(s.name))
          throw Error(TomlWhere(file, n) + ": a setting needs a name of letters, digits and . _ = + - (it names folders)");
        for (const SweepSetting& o : spec.settings)
          if (o.name == s.name) throw Error(TomlWhere(file, n) + ": setting '" + s.name + "' is defined twice");
        spec.settings.push_back(std::move(s));
      }
    } else if (k == "grid") {
      if (!value.is_table()) throw Error(TomlWhere(file, value) + ": grid must be a table of key = [values]");
      for (const auto& [gk, gv] : *value.as_table()) {
        const std::string gkey(gk.str());
        if (!gv.is_array() || gv.as_array()->empty())
          throw Error(TomlWhere(file, gv) + ": grid." + gkey + " must be a non-empty array of values");
        std::vector<std::string> values;
        for (const toml::node& v : *gv.as_array()) values.push_back(OverrideText(file, v, "grid." + gkey));
        spec.grid.push_back({gkey, values});
      }
    } else if (k == "run") {
      if (!value.is_table()) throw Error(TomlWhere(file, value) + ": run must be a table");
      ReadSteps(file, *value.as_table(), &spec.steps, folder);
    } else if (k == "slurm") {
      if (!value.is_table()) throw Error(TomlWhere(file, value) + ": slurm must be a table");
      ReadSlurm(file, *value.as_table(), &spec.slurm);
    } else {
      throw Error(TomlWhere(file, value) + ": unknown key '" + k +
                  "' (known: name, base_config, set, seeds, [[setting]], [grid], [run], [slurm])");
    }
  }
  if (!have_seeds) throw Error(file + ": no seeds (e.g. seeds = [1, 2, 3])");
  if (!IsSafeName(spec.name)) throw Error(file + ": name '" + spec.name + "' must be letters, digits and . _ = + -");
  if (const std::string err = spec.steps.Validate(); !err.empty()) throw Error(file + ": " + err);
  return spec;
}

SweepPlan ExpandSweep(const SweepSpec& spec) {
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
      if (!IsSafeName(e.name))
        throw Error(spec.file + ": setting name '" + e.name + "' (from the grid) is not a folder name");
      e.overrides = s.overrides;
      e.overrides.insert(e.overrides.end(), grid_overrides.begin(), grid_overrides.end());
      expanded.push_back(std::move(e));
    }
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
      for (const SweepRun& o : plan.runs)
        if (o.name == run.name) throw Error(spec.file + ": two runs are named " + run.name);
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
  const std::string plan_text = PlanJson(plan).dump(2) + "\n";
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
    for (const SweepRun& r : plan.runs)
      if (FindRun(old, r.name).config_toml != r.config_toml)
        throw Error(dir + " holds another sweep (run " + r.name + " has another config); choose another --out");
    if (ReadFile(plan_file) != plan_text) WriteFileAtomic(plan_file, plan_text);
    return;
  }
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
      if (!IsSafeName(run.name)) throw Error(file + ": run name '" + run.name + "' is not a folder name");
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

const char* RunStateName(RunState s) {
  switch (s) {
    case RunState::kNotStarted: return "not started";
    case RunState::kRunning: return "running";
    case RunState::kInterrupted: return "interrupted";
    case RunState::kFailed: return "failed";
    case RunState::kDone: return "done";
  }
  return "?";
}

namespace {

// Episodes in progress.csv (rows after the header); 0 if there is none.
int ProgressRows(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return 0;
  int lines = 0;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) ++lines;
  return lines > 0 ? lines - 1 : 0;
}

// Whether a task holds the run's lock (a shared lock cannot be had).
bool TaskHoldsRun(const std::string& lock_file) {
  const int fd = ::open(lock_file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // also drops the shared lock if it was taken
  return held;
}

}  // namespace

RunTaskLock::RunTaskLock(const std::string& dir, const SweepRun& run) {
  const std::string file = StateFile(dir, run, "lock");
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(file + ": cannot open: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    throw Error("run " + run.name + " of " + dir + " is being run by another task");
  }
}

RunTaskLock::~RunTaskLock() {
  if (fd_ >= 0) ::close(fd_);
}

RunStatus InspectRun(const std::string& dir, const SweepRun& run) {
  RunStatus s;
  const std::string run_dir = SweepRunDir(dir, run);
  s.episodes_done = ProgressRows(run_dir + "/progress.csv");
  if (FileExists(StateFile(dir, run, "done"))) {
    s.state = RunState::kDone;
  } else if (FileExists(StateFile(dir, run, "failed"))) {
    s.state = RunState::kFailed;
    s.failure = ReadFile(StateFile(dir, run, "failed"));
    while (!s.failure.empty() && s.failure.back() == '\n') s.failure.pop_back();
  } else if (TaskHoldsRun(StateFile(dir, run, "lock"))) {
    s.state = RunState::kRunning;
  } else if (FileExists(run_dir + "/" + kCheckpointFileName)) {
    s.state = RunState::kInterrupted;
  }
  return s;
}

void MarkRunDone(const std::string& dir, const SweepRun& run) {
  ClearRunFailure(dir, run);
  WriteFileAtomic(StateFile(dir, run, "done"), "done\n");
}

void MarkRunFailed(const std::string& dir, const SweepRun& run, const std::string& why) {
  WriteFileAtomic(StateFile(dir, run, "failed"), why + "\n");
}

void ClearRunFailure(const std::string& dir, const SweepRun& run) {
  std::error_code ec;
  fs::remove(StateFile(dir, run, "failed"), ec);
}

}  // namespace pf
