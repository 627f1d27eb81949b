// _core.Env (one environment, wrapped by pathfollow.PathFollowEnv) and
// _core.VectorEnv (wrapped by pathfollow.VectorEnv).
#include <algorithm>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

#include "bindings.h"
#include "object_lock.h"
#include "env_handle.h"
#include "common/error.h"
#include "env/env.h"
#include "env/vector_env.h"
#include "track/opendrive.h"
#include "track/path.h"

namespace pf::python {

namespace {

// The arrays one reset or step returns, allocated per call (callers keep
// them, e.g. in a replay buffer) and written by C++ without the GIL.
struct VectorArrays {
  VectorArrays(py::ssize_t n, py::ssize_t obs_size)
      : obs({n, obs_size}), reward(n), terminated(n), truncated(n), cte(n), v_ref(n), s(n), progress(n),
        end_reason(n), path_seed(n) {}
  F32Array obs;
  py::array_t<double> reward;
  py::array_t<bool> terminated, truncated;
  py::array_t<double> cte, v_ref, s, progress;
  py::array_t<std::int8_t> end_reason;
  py::array_t<std::uint64_t> path_seed;

  VectorEnvOutput Output() {
    return {obs.mutable_data(), reward.mutable_data(), terminated.mutable_data(), truncated.mutable_data(),
            cte.mutable_data(), v_ref.mutable_data(),   s.mutable_data(),          progress.mutable_data(),
            end_reason.mutable_data(), path_seed.mutable_data()};
  }
  py::tuple Tuple() const {
    return py::make_tuple(obs, reward, terminated, truncated, cte, v_ref, s, progress, end_reason, path_seed);
  }
};

class VectorHandle {
 public:
  VectorHandle(int num_envs, const std::string& config_file, const std::vector<std::string>& overrides,
               std::uint64_t path_seeds)
      : cfg_(ResolveFromPython(config_file, overrides)),
        vec_(num_envs, [this] { return MakeEnv(cfg_); }, Options(path_seeds)) {}

  py::tuple Reset(const std::optional<py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast>>& seeds) {
    if (seeds && (seeds->ndim() != 1 || seeds->size() != vec_.num_envs()))
      throw Error("VectorEnv.reset: give one seed per environment (" + std::to_string(vec_.num_envs()) + ")");
    const CallScope call;  // releases the GIL (object_lock.h)
    VectorArrays a(vec_.num_envs(), vec_.obs_size());
    const VectorEnvOutput out = a.Output();
    const std::uint64_t* s = seeds ? seeds->data() : nullptr;
    {
      const ReleasedGil release;
      const std::lock_guard<std::mutex> lock(mutex_);  // taken without the GIL (object_lock.h)
      vec_.Reset(s, out);
    }
    return a.Tuple();
  }

  // Float32 actions (what torch and Box.sample give) are read as they are;
  // anything else is converted to float64 first.
  py::tuple Step(const py::array& actions) {
    if (actions.ndim() != 2 || actions.shape(0) != vec_.num_envs() || actions.shape(1) != kActionSize)
      throw Error("VectorEnv.step: actions must have shape (" + std::to_string(vec_.num_envs()) + ", 2), got " +
                  ShapeText(actions));
    const CallScope call;
    VectorArrays a(vec_.num_envs(), vec_.obs_size());
    const VectorEnvOutput out = a.Output();
    if (py::isinstance<py::array_t<float>>(actions) && (actions.flags() & py::array::c_style)) {
      const auto f = py::array_t<float>::ensure(actions);
      const float* p = f.data();
      const ReleasedGil release;
      const std::lock_guard<std::mutex> lock(mutex_);
      vec_.Step(p, out);
    } else {
      const auto d = F64Array::ensure(actions);
      if (!d) throw Error("VectorEnv.step: actions must be numbers");
      const double* p = d.data();
      const ReleasedGil release;
      const std::lock_guard<std::mutex> lock(mutex_);
      vec_.Step(p, out);
    }
    return a.Tuple();
  }

  int num_envs() const { return vec_.num_envs(); }
  int obs_size() const { return vec_.obs_size(); }
  double dt() const { return cfg_.vehicle.dt; }

 private:
  static VectorEnvOptions Options(std::uint64_t path_seeds) {
    VectorEnvOptions o;
    o.path_seeds = path_seeds;
    return o;
  }
  static std::string ShapeText(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
    return s + (a.ndim() == 1 ? ",)" : ")");
  }

  Config cfg_;
  VectorEnv vec_;
  // Serialises Reset and Step, which run with the GIL released (the
  // configuration and num_envs never change and are read without it).
  std::mutex mutex_;
};

}  // namespace

void BindEnv(py::module_& m) {
  py::class_<EnvHandle>(m, "Env")
      .def(py::init<const std::string&, const std::vector<std::string>&, std::uint64_t>(), py::arg("config_file"),
           py::arg("overrides"), py::arg("path_seeds"))
      .def("seed", &EnvHandle::Seed)
      .def("reset_generated", &EnvHandle::ResetGenerated)
      .def("reset_seed", &EnvHandle::ResetSeed)
      .def("reset_path", &EnvHandle::ResetPath)
      .def("reset_csv", &EnvHandle::ResetCsv)
      .def("step", &EnvHandle::Step)
      .def("observation", &EnvHandle::Observation)
      .def("info", &EnvHandle::Info)
      .def("state", &EnvHandle::State)
      .def("path", &EnvHandle::PathArrays)
      .def_property_readonly("obs_size", [](EnvHandle& h) { return AgentObservationSize(h.env()); })
      .def_property_readonly("dt", [](EnvHandle& h) { return h.config().vehicle.dt; })
      .def_property_readonly("steps", [](EnvHandle& h) { return h.env().steps(); })
      .def_property_readonly("done", [](EnvHandle& h) { return h.env().done(); })
      .def_property_readonly("time_limit_steps", [](EnvHandle& h) { return h.env().time_limit_steps(); })
      .def_property_readonly("wheelbase", [](EnvHandle& h) { return h.config().vehicle.wheelbase; })
      .def("config_toml", [](EnvHandle& h) { return ConfigToToml(h.config()); });

  py::class_<VectorHandle>(m, "VectorEnv")
      .def(py::init<int, const std::string&, const std::vector<std::string>&, std::uint64_t>(),
           py::arg("num_envs"), py::arg("config_file"), py::arg("overrides"), py::arg("path_seeds"))
      .def("reset", &VectorHandle::Reset, py::arg("seeds"))
      .def("step", &VectorHandle::Step, py::arg("actions"))
      .def_property_readonly("num_envs", &VectorHandle::num_envs)
      .def_property_readonly("obs_size", &VectorHandle::obs_size)
      .def_property_readonly("dt", &VectorHandle::dt);

  // pathfollow.import_opendrive: `pathfollow path import` (track/opendrive.h);
  // spacing and max_lateral_accel < 0 take the config's path settings.
  m.def(
      "import_opendrive",
      [](const std::string& file, const std::vector<std::string>& roads, int lane, double from, double length,
         double spacing, double max_lateral_accel, double speed, const std::string& config_file,
         const std::vector<std::string>& overrides) {
        const Config cfg = ResolveFromPython(config_file, overrides);
        OdrImportOptions o;
        o.roads = roads;
        o.lane = lane;
        o.from = from;
        o.length = length;
        o.spacing = spacing < 0.0 ? cfg.path.waypoint_spacing : spacing;
        o.max_lateral_accel = max_lateral_accel < 0.0 ? cfg.path.max_lateral_accel : max_lateral_accel;
        o.max_long_accel = cfg.vehicle.max_accel;
        o.speed = speed;
        const Path p = ImportOpenDrive(LoadOpenDrive(file), o);
        auto array = [](const std::vector<double>& v) {
          py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
          std::copy(v.begin(), v.end(), a.mutable_data());
          return a;
        };
        return py::make_tuple(array(p.x), array(p.y), array(p.v_ref));
      },
      py::arg("file"), py::arg("roads"), py::arg("lane"), py::arg("from_s"), py::arg("length"), py::arg("spacing"),
      py::arg("max_lateral_accel"), py::arg("speed"), py::arg("config_file"), py::arg("overrides"));
}

}  // namespace pf::python
