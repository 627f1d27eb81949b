// The run configuration: one plain struct per concern, each field with its
// default and meaning beside it (in the struct's own header), gathered here.
//
// Files are TOML, one table per section:
//   [vehicle]  dt = 0.05
// Every key is known: an unknown section or key, a value of the wrong type,
// or a value out of range is an error naming the file, line and key. Each
// setting's range is its module's (the params structs' Ranges tables);
// `pathfollow config` lists them.
// Command-line overrides use the same names: --set vehicle.dt=0.05.
// Every run writes its resolved config (all keys, with their help text) next
// to its results, so a result always says how it was obtained.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "agent/policy.h"
#include "agent/train_params.h"
#include "common/range_check.h"
#include "control/mpc.h"
#include "control/pure_pursuit.h"
#include "control/shield_params.h"
#include "control/stanley.h"
#include "env/env.h"
#include "eval/evaluate.h"
#include "sim/perturb.h"
#include "sim/vehicle.h"
#include "track/path.h"

namespace pf {

struct Config {
  VehicleParams vehicle;           // [vehicle]
  PathGenParams path;              // [path]
  EnvParams env;                   // [env] and [reward]
  PerturbParams perturb;           // [perturb]: the simulated world's departures from the ideal one
  EvalParams eval;                 // [eval]
  TrainParams train;               // [train], [agent], [learner], [td3], [sac]
  PurePursuitParams pure_pursuit;  // [pure_pursuit]
  StanleyParams stanley;           // [stanley]
  MpcParams mpc;                   // [mpc]
  PolicyParams policy;             // [policy]: how a learned policy is deployed
  ShieldParams shield;             // [shield]: the runtime monitor of --shield (docs/safety.md)

  // Empty if valid, else the first problem, naming section.key: every
  // setting in its range (ConfigField::range), then the rules between
  // settings (a < b, whole steps of vehicle.dt, conditional requirements).
  std::string Validate() const;
};

// One documented setting.
struct ConfigField {
  using Ref = std::variant<double*, int*, std::uint64_t*, bool*, std::string*>;
  std::string section, key, help;
  std::function<Ref(Config&)> ref;
  Range range;  // the allowed values: the module's own (its params struct's Ranges)
  std::string name() const { return section + "." + key; }
  // "" if the setting's value in `cfg` is in its range, else
  // "section.key = value: must be ...".
  std::string Check(Config& cfg) const;
  // The allowed values as `pathfollow config` lists them ("[1, 200]",
  // "\"kinematic\" or \"dynamic\"", "true or false").
  std::string RangeText() const;
};

// Every setting, in the order the resolved config lists them.
const std::vector<ConfigField>& ConfigFields();

// Where each setting was given ("FILE:LINE" or "--set KEY=VALUE"), by
// "section.key", so that a value out of range is reported where it was set.
using ConfigOrigins = std::map<std::string, std::string>;

// Reads a TOML file over `cfg` (keys not in the file keep their values).
// Throws pf::Error "FILE:LINE: ..." on any problem. Does not call Validate.
// Records where each key was set in `origins` if given.
void LoadConfigFile(const std::string& file, Config* cfg, ConfigOrigins* origins = nullptr);

// The same for TOML text (a config saved in a sweep plan, say), its errors
// named by `where`.
void LoadConfigText(const std::string& text, const std::string& where, Config* cfg);

// Applies "section.key=value". Throws pf::Error naming the override.
void ApplyOverride(const std::string& assignment, Config* cfg);

// The whole config as TOML, each key preceded by its help text (and with
// kHelpAndRanges, by its allowed values); loading it back gives the same
// Config. The files written beside results use kHelp.
enum class TomlComments { kHelp, kHelpAndRanges };
std::string ConfigToToml(const Config& cfg, TomlComments comments = TomlComments::kHelp);

// The environment a config describes: its nominal vehicle, episode rules,
// path generator and perturbation. Every front end builds it here.
PathFollowEnv MakeEnv(const Config& cfg);

// Loads (optional) file, applies overrides, validates; throws on any error.
Config ResolveConfig(const std::string& file, const std::vector<std::string>& overrides);

}  // namespace pf
