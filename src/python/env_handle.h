// _core.Env: one environment as the Python PathFollowEnv drives it; also
// what controllers and policies act on from Python.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bindings.h"
#include "common/error.h"
#include "env/env.h"
#include "env/vector_env.h"
#include "track/path.h"

namespace pf::python {

using F32Array = py::array_t<float, py::array::c_style>;
using F64Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// One environment with its episode-seed stream (env/vector_env.h), so a
// single environment and environment i of a VectorEnv drive the same paths.
class EnvHandle {
 public:
  // path_seeds as VectorEnvOptions::path_seeds (0: any training seed).
  EnvHandle(const std::string& config_file, const std::vector<std::string>& overrides, std::uint64_t path_seeds)
      : cfg_(ResolveFromPython(config_file, overrides)), env_(MakeEnv(cfg_)),
        seeds_(0, PathSeedLimit(path_seeds)) {}

  void Seed(std::uint64_t seed) { seeds_.Seed(seed); }
  void ResetGenerated() { ResetSeed(seeds_.Next()); }
  void ResetSeed(std::uint64_t path_seed) {
    env_.Reset(path_seed);
    path_seed_ = path_seed;
  }
  void ResetPath(const F64Array& x, const F64Array& y, const F64Array& v_ref) {
    if (x.ndim() != 1 || y.ndim() != 1 || v_ref.ndim() != 1 || x.size() != y.size() || x.size() != v_ref.size())
      throw Error("path: x, y and v_ref must be 1-D arrays of the same length");
    Path p;
    p.x.assign(x.data(), x.data() + x.size());
    p.y.assign(y.data(), y.data() + y.size());
    p.v_ref.assign(v_ref.data(), v_ref.data() + v_ref.size());
    p.ComputeArcLength();
    env_.Reset(p);
    path_seed_.reset();
  }
  void ResetCsv(const std::string& file) {
    env_.Reset(LoadPathCsv(file));
    path_seed_.reset();
  }

  // (reward, terminated, truncated); the observation is read separately.
  py::tuple Step(const F64Array& action) {
    if (action.ndim() != 1 || action.size() != kActionSize)
      throw Error("env.step: the action must have shape (2,) (steering, acceleration)");
    const StepResult r = env_.Step({action.data()[0], action.data()[1]});
    return py::make_tuple(r.reward, r.terminated, r.truncated);
  }

  F32Array Observation() const {
    F32Array out(AgentObservationSize(env_));
    WriteAgentObservation(env_, out.mutable_data());
    return out;
  }
  py::dict Info() const {
    const StepInfo& i = env_.info();
    py::dict d;
    d["cte"] = i.cte;
    d["v_ref"] = i.v_ref;
    d["s"] = i.s;
    d["progress"] = i.progress;
    d["end_reason"] = EndReasonName(i.end_reason);
    d["path_seed"] = path_seed_ ? py::object(py::int_(*path_seed_)) : py::object(py::none());
    return d;
  }
  py::tuple State() const {
    const VehicleState& s = env_.state();
    return py::make_tuple(s.x, s.y, s.theta, s.v, s.delta);
  }
  py::tuple PathArrays() const {
    const Path& p = env_.path();
    return py::make_tuple(ToArray(p.x), ToArray(p.y), ToArray(p.v_ref), ToArray(p.s));
  }

  PathFollowEnv& env() { return env_; }
  const Config& config() const { return cfg_; }

 private:
  static std::uint64_t PathSeedLimit(std::uint64_t path_seeds) {
    VectorEnvOptions o;
    o.path_seeds = path_seeds;
    if (const std::string err = o.Validate(); !err.empty()) throw Error(err);
    return path_seeds > 0 ? path_seeds : kTestSeedBase;
  }
  static py::array_t<double> ToArray(const std::vector<double>& v) {
    return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
  }

  Config cfg_;
  PathFollowEnv env_;
  EpisodeSeeds seeds_;
  std::optional<std::uint64_t> path_seed_;
};

}  // namespace pf::python
