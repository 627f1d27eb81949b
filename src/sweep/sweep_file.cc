#include "sweep/sweep_file.h"

#include <cctype>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/range_check.h"
#include "config/config.h"
#include "config/toml_file.h"
#include "study/robustness.h"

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
      // Read now, not after the first run's training: a missing or bad file
      // stops the sweep before anything runs.
      if (!c.empty()) {
        if (!FileExists(steps->robustness_conditions))
          throw Error(TomlWhere(file, value) + ": run.robustness_conditions: " + steps->robustness_conditions +
                      " does not exist");
        LoadConditions(steps->robustness_conditions);
      }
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

}  // namespace

bool IsSafeSweepName(const std::string& s) { return IsSafeName(s); }

std::string SweepSteps::Validate() const {
  if (std::string err = ValidationTracksRange().Check("run.validation_tracks", validation_tracks); !err.empty())
    return err;
  if (!robustness_conditions.empty() && !robustness) return "run.robustness_conditions needs run.robustness = true";
  return {};
}

std::string SlurmOptions::Validate() const {
  if (!IsSlurmTime(time)) return "slurm.time '" + time + "' is not a time limit (minutes, HH:MM:SS or D-HH:MM:SS)";
  if (SlurmTimeSeconds(time) <= 0) return "slurm.time '" + time + "' must be positive";
  // Slurm keeps the limit in 32-bit minutes: a larger one would wrap around.
  if (SlurmTimeSeconds(time) > 365L * 86400) return "slurm.time '" + time + "' is more than 365 days";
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

}  // namespace pf
