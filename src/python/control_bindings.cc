// _core.Controller, _core.Policy, make_controller, load_policy and evaluate:
// the registry's controllers, trained policies and Python callables all
// driven by the C++ evaluation harness (eval/evaluate.h).
#include <optional>
#include <iomanip>
#include <sstream>
#include <cstddef>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "study/describe.h"
#include "agent/adaptive_mpc.h"
#include "agent/policy.h"
#include "bindings.h"
#include "common/error.h"
#include "common/checksum.h"
#include "common/io.h"
#include "config/controller_factory.h"
#include "env_handle.h"
#include "object_lock.h"
#include "eval/evaluate.h"
#include "eval/provenance.h"
#include "eval/results_io.h"

namespace pf::python {

namespace {

// A Python callable as a Controller: called with the agent's observation
// (float32, the 77 numbers then the action history, exactly what
// PathFollowEnv.step returns) and returning (steering, acceleration). If it
// has a reset() method, that is called before every track.
class CallableController : public Controller {
 public:
  CallableController(py::object fn, int action_history)
      : fn_(std::move(fn)), history_len_(2 * action_history) {
    name_ = py::hasattr(fn_, "name") && py::isinstance<py::str>(fn_.attr("name"))
                ? fn_.attr("name").cast<std::string>()
                : py::str(py::type::of(fn_).attr("__name__")).cast<std::string>();
  }
  ~CallableController() override {
    const HeldGil gil;
    fn_ = py::object();
  }

  std::string name() const override { return name_; }

  void Reset(const ControlInput&) override {
    history_.fill(0.0);
    const HeldGil gil;
    if (py::hasattr(fn_, "reset")) fn_.attr("reset")();
  }

  Action Act(const ControlInput& in) override {
    const HeldGil gil;
    F32Array obs(kObsSize + history_len_);
    float* o = obs.mutable_data();
    for (int k = 0; k < kObsSize; ++k) o[k] = static_cast<float>(in.observation[static_cast<std::size_t>(k)]);
    for (int k = 0; k < history_len_; ++k) o[kObsSize + k] = static_cast<float>(history_[static_cast<std::size_t>(k)]);
    const auto out = F64Array::ensure(fn_(obs));
    if (!out || out.size() != kActionSize)
      throw Error("evaluate: " + name_ + " must return 2 numbers (steering, acceleration)");
    const Action a{out.data()[0], out.data()[1]};
    if (history_len_ > 0) {
      std::copy_backward(history_.begin(), history_.begin() + history_len_ - 2, history_.begin() + history_len_);
      history_[0] = std::clamp(a[0], -1.0, 1.0);
      history_[1] = std::clamp(a[1], -1.0, 1.0);
    }
    return a;
  }

 private:
  py::object fn_;
  std::string name_;
  int history_len_;
  ActionHistory history_{};
};

// A controller as the harness drives it from Python: the controller itself,
// except that once the interpreter exits (object_lock.h) the evaluation's
// thread parks before the next step instead of finishing the evaluation.
class ParkingController : public Controller {
 public:
  explicit ParkingController(Controller& c) : c_(c) {}
  std::string name() const override { return c_.name(); }
  void Reset(const ControlInput& in) override {
    gil_detail::ParkIfExiting();
    c_.Reset(in);
  }
  Action Act(const ControlInput& in) override {
    gil_detail::ParkIfExiting();
    return c_.Act(in);
  }
  void Sent(const Action& sent) override { c_.Sent(sent); }
  const Observation* acted_on_observation() const override { return c_.acted_on_observation(); }
  const Supervision* supervision() const override { return c_.supervision(); }
  std::string primary_name() const override { return c_.primary_name(); }
  std::string fallback_name() const override { return c_.fallback_name(); }

 private:
  Controller& c_;
};

py::array_t<double> ActionArray(const Action& a) { return py::array_t<double>(2, a.data()); }

// The per-step log as named float64 columns (the columns of track_NN.csv).
py::dict LogColumns(const std::vector<StepRecord>& log) {
  struct Column {
    const char* name;
    double StepRecord::*field;
  };
  static const Column columns[] = {
      {"t", &StepRecord::t},           {"x", &StepRecord::x},
      {"y", &StepRecord::y},           {"theta", &StepRecord::theta},
      {"v", &StepRecord::v},           {"delta", &StepRecord::delta},
      {"a0", &StepRecord::a0},         {"a1", &StepRecord::a1},
      {"cte", &StepRecord::cte},       {"v_ref", &StepRecord::v_ref},
      {"s", &StepRecord::s},           {"reward", &StepRecord::reward},
      {"signed_cte", &StepRecord::signed_cte}, {"est_x", &StepRecord::est_x},
      {"est_y", &StepRecord::est_y},   {"est_theta", &StepRecord::est_theta},
      {"est_v", &StepRecord::est_v},   {"applied_a0", &StepRecord::applied_a0},
      {"applied_a1", &StepRecord::applied_a1}};
  // Every double of StepRecord is a column; the shield's two integer fields
  // follow them and are added below.
  static_assert(offsetof(StepRecord, actor) == std::size(columns) * sizeof(double), "every StepRecord field is a column");
  py::dict d;
  for (const Column& c : columns) {
    py::array_t<double> col(static_cast<py::ssize_t>(log.size()));
    double* dst = col.mutable_data();
    for (std::size_t i = 0; i < log.size(); ++i) dst[i] = log[i].*c.field;
    d[c.name] = col;
  }
  if (!log.empty() && log.front().actor >= 0) {  // the columns track_NN.csv has under a shield
    py::array_t<int> actor(static_cast<py::ssize_t>(log.size()));
    py::array_t<unsigned> triggers(static_cast<py::ssize_t>(log.size()));
    for (std::size_t i = 0; i < log.size(); ++i) {
      actor.mutable_data()[i] = log[i].actor;
      triggers.mutable_data()[i] = log[i].triggers;
    }
    d["actor"] = actor;
    d["triggers"] = triggers;
  }
  return d;
}

py::dict PathColumns(const Path& p) {
  py::dict d;
  d["x"] = py::array_t<double>(static_cast<py::ssize_t>(p.size()), p.x.data());
  d["y"] = py::array_t<double>(static_cast<py::ssize_t>(p.size()), p.y.data());
  d["v_ref"] = py::array_t<double>(static_cast<py::ssize_t>(p.size()), p.v_ref.data());
  return d;
}

// What Evaluate drove, as `pathfollow eval` records it; a path given as
// arrays is named "<arrays>" with the SHA-256 of its CSV form, and the
// command line is the Python process's sys.argv.
Provenance DescribePythonEvaluation(const Config& cfg, const Controller& c, const std::string& path_csv,
                                    const Path* path_arrays) {
  const auto* policy = dynamic_cast<const PolicyController*>(&c);
  Provenance p = policy && !policy->file().empty() ? DescribeEvaluation(cfg, "", policy->file(), path_csv)
                                                   : DescribeEvaluation(cfg, c.name(), "", path_csv);
  if (path_arrays) {
    p.path_file = "<arrays>";
    p.path_sha256 = Sha256Hex(PathToCsv(*path_arrays));
  }
  p.version = PATHFOLLOW_VERSION;
  const py::module_ sys = py::module_::import("sys");
  if (py::hasattr(sys, "argv")) {
    std::vector<std::string> argv{"python"};
    for (const py::handle a : sys.attr("argv")) argv.push_back(py::str(a).cast<std::string>());
    std::vector<const char*> ptrs;
    for (const std::string& a : argv) ptrs.push_back(a.c_str());
    p.command_line = QuotedCommandLine(static_cast<int>(ptrs.size()), ptrs.data());
  }
  return p;
}

// Drives `controller` (a _core.Controller or a Python callable) on the
// config's test tracks or on `path` (a CSV file name, or x, y, v_ref arrays).
py::dict Evaluate(py::object controller, const std::string& config_file, const std::vector<std::string>& overrides,
                  const std::string& path_csv, const std::optional<py::tuple>& path_arrays, bool keep_log,
                  const std::string& out_dir) {
  const CallScope call;  // releases the GIL and drives callables (object_lock.h)
  const Config cfg = ResolveFromPython(config_file, overrides);
  std::unique_ptr<Controller> adapter;
  std::optional<ObjectGuard> guard;  // one evaluation (or act) at a time per controller
  Controller* c = nullptr;
  if (py::isinstance<Controller>(controller)) {
    guard.emplace(controller);
    c = controller.cast<Controller*>();
  } else if (PyCallable_Check(controller.ptr())) {
    adapter = std::make_unique<CallableController>(controller, cfg.env.action_history);
    c = adapter.get();
  } else {
    throw Error("evaluate: give a controller, a policy or a callable observation -> action");
  }
  std::optional<Path> path;
  if (!path_csv.empty()) path = LoadPathCsv(path_csv);
  if (path_arrays) {
    if (path_arrays->size() != 3) throw Error("evaluate: path must be (x, y, v_ref) arrays or a CSV file name");
    Path p;
    p.x = (*path_arrays)[0].cast<std::vector<double>>();
    p.y = (*path_arrays)[1].cast<std::vector<double>>();
    p.v_ref = (*path_arrays)[2].cast<std::vector<double>>();
    if (p.x.size() != p.y.size() || p.x.size() != p.v_ref.size())
      throw Error("path: x, y and v_ref must have the same length");
    p.ComputeArcLength();
    if (const std::string err = p.Validate(); !err.empty()) throw Error("path: " + err);
    path = std::move(p);
  }
  if (path) {  // at the waypoint spacing the policies read (track/path.h, AtWaypointSpacing)
    SpacedPath spaced = AtWaypointSpacing(*path, cfg.path.waypoint_spacing);
    if (spaced.resampled) {
      std::ostringstream note;
      note << std::setprecision(3) << "evaluate: the path's waypoints are " << spaced.median_spacing
           << " m apart (median); resampled to every " << cfg.path.waypoint_spacing
           << " m of arc length (path.waypoint_spacing: the policies read the waypoints ahead by index)";
      if (PyErr_WarnEx(PyExc_UserWarning, note.str().c_str(), 1) != 0) throw py::error_already_set();
      path = std::move(spaced.path);
    }
  }
  PathFollowEnv env = MakeEnv(cfg);
  EvalResult r;
  {
    const ReleasedGil release;  // a callable takes it back for each step
    ParkingController driven(*c);
    r = path ? EvaluateOnPath(driven, env, *path, keep_log) : EvaluateOnSeeds(driven, env, cfg.eval, keep_log);
  }
  r.provenance = DescribePythonEvaluation(cfg, *c, path_csv, path_arrays ? &*path : nullptr);
  if (!out_dir.empty()) {
    WriteEvalResults(r, out_dir);
    WriteFileAtomic(out_dir + "/config.toml", ConfigToToml(cfg));
  }
  py::list tracks;
  for (const TrackResult& t : r.tracks) {
    py::dict d;
    d["log"] = LogColumns(t.log);
    d["path"] = PathColumns(t.path);
    d["act_seconds"] = py::array_t<double>(static_cast<py::ssize_t>(t.act_seconds.size()), t.act_seconds.data());
    d["episode_return"] = t.metrics.episode_return;
    tracks.append(d);
  }
  py::dict d;
  d["results_json"] = ResultsJson(r);
  d["timing_json"] = TimingJson(r);
  d["results_md"] = ResultsMarkdown(r);
  d["tracks"] = tracks;
  return d;
}

// The environment a controller's reset or act is given: a PathFollowEnv or
// its .core (an _core.Env).
EnvHandle& EnvArgument(const py::handle env, const char* what) {
  if (py::isinstance<EnvHandle>(env)) return env.cast<EnvHandle&>();
  if (py::hasattr(env, "core")) {
    const py::object core = env.attr("core");
    if (py::isinstance<EnvHandle>(core)) return core.cast<EnvHandle&>();
  }
  throw Error(std::string(what) + ": give the environment (a pathfollow.PathFollowEnv or its .core), got " +
              py::str(py::type::of(env).attr("__name__")).cast<std::string>());
}

// An argument as float64 numbers (any array-like of numbers).
F64Array NumberArray(const py::handle value, const char* what) {
  F64Array a = F64Array::ensure(value);
  if (!a) throw Error(std::string(what) + " must be numbers, got " +
                      py::str(py::type::of(value).attr("__name__")).cast<std::string>());
  return a;
}

// "(77,)", "(3, 77)": an array's shape as numpy prints it.
std::string ShapeOf(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// policy(obs), policy.predict(obs): one observation (77 numbers, then the
// action history the policy was trained with, as PathFollowEnv returns
// them) -> (2,) action, or a batch (n, width) -> (n, 2) actions. Each row
// is acted on alone (ActOnAgentObservation): the policy's own history of an
// episode (Act, act_on_observation) is neither read nor changed.
py::array_t<double> ActBatch(py::object self, py::handle obs_arg) {
  const F64Array obs = NumberArray(obs_arg, "policy: the observation");
  const ObjectGuard guard(self);
  PolicyController& p = self.cast<PolicyController&>();
  if (p.settings().residual)
    throw Error("policy: a residual policy needs its base's action: use act_on_observation(observation, "
                "base_action=...) or evaluate(...)");
  const int history = 2 * p.settings().action_history;
  const py::ssize_t width = kObsSize + history;
  const bool one = obs.ndim() == 1 && obs.shape(0) == width;
  const bool batch = obs.ndim() == 2 && obs.shape(1) == width;
  if (!one && !batch)
    throw Error("policy: the observation must have shape (" + std::to_string(width) + ",) or (n, " +
                std::to_string(width) + ")" +
                (history ? " (77 observations and an action history of " + std::to_string(history / 2) + ")" : "") +
                ", got " + ShapeOf(obs));
  const py::ssize_t rows = one ? 1 : obs.shape(0);
  const double* data = obs.data();
  for (py::ssize_t k = 0; k < rows * width; ++k)
    if (!std::isfinite(data[k]))
      throw Error("policy: observation" + (one ? std::string() : " row " + std::to_string(k / width)) +
                  " holds a NaN or an infinity at index " + std::to_string(k % width));
  std::vector<double> out(static_cast<std::size_t>(2 * rows));
  {
    const CallScope call;
    const ReleasedGil release;
    Observation o;
    for (py::ssize_t r = 0; r < rows; ++r) {
      const double* row = data + r * width;
      std::copy(row, row + kObsSize, o.begin());
      const Action a = p.ActOnAgentObservation(o, row + kObsSize);
      out[static_cast<std::size_t>(2 * r)] = a[0];
      out[static_cast<std::size_t>(2 * r + 1)] = a[1];
    }
  }
  if (one) return py::array_t<double>(2, out.data());
  return py::array_t<double>({rows, py::ssize_t{2}}, out.data());
}

}  // namespace

void BindControl(py::module_& m) {
  BindObjectLock(m);
  // Every method takes the object's lock (object_lock.h) before it reads
  // or changes the controller, so one controller is never driven by two
  // threads at once; the environment is read with the GIL held.
  py::class_<Controller>(m, "Controller", py::dynamic_attr())
      .def_property_readonly("name",
                             [](py::object self) {
                               const ObjectGuard guard(self);
                               return self.cast<Controller&>().name();
                             })
      .def(
          "reset",
          [](py::object self, py::handle env) {
            const ObjectGuard guard(self);
            self.cast<Controller&>().Reset(EnvArgument(env, "Controller.reset").env().control_input());
          },
          py::arg("env"))
      .def(
          "act",
          [](py::object self, py::handle env) {
            const ObjectGuard guard(self);
            return ActionArray(self.cast<Controller&>().Act(EnvArgument(env, "Controller.act").env().control_input()));
          },
          py::arg("env"));

  py::class_<PolicyController, Controller>(m, "Policy", py::dynamic_attr())
      .def("act_on_observation",
           [](py::object self, py::handle obs_arg, py::handle base_arg) {
             const F64Array obs = NumberArray(obs_arg, "policy: the observation");
             std::optional<F64Array> base_action;
             if (!base_arg.is_none()) base_action = NumberArray(base_arg, "policy: base_action");
             const ObjectGuard guard(self);
             PolicyController& p = self.cast<PolicyController&>();
             if (obs.ndim() != 1 || obs.size() != kObsSize)
               throw Error("policy: the observation must have shape (77,)");
             if (!std::all_of(obs.data(), obs.data() + kObsSize, [](double v) { return std::isfinite(v); }))
               throw Error("policy: the observation holds a NaN or an infinity");
             const bool residual = p.settings().residual.has_value();
             if (residual != base_action.has_value())
               throw Error(residual ? "policy: a residual policy needs its base's action (base_action=...)"
                                    : "policy: base_action is only for a residual policy");
             Action base{0.0, 0.0};
             if (base_action) {
               if (base_action->ndim() != 1 || base_action->size() != 2)
                 throw Error("policy: base_action must have shape (2,)");
               base = {base_action->at(0), base_action->at(1)};
               if (!std::isfinite(base[0]) || !std::isfinite(base[1]))
                 throw Error("policy: base_action holds a NaN or an infinity");
             }
             Observation o;
             std::copy(obs.data(), obs.data() + kObsSize, o.begin());
             return ActionArray(p.ActOnObservation(o, base));
           },
           py::arg("observation"), py::arg("base_action") = py::none())
      .def("_act_batch", &ActBatch, py::arg("observation"))
      .def_property_readonly("observation_size",
                             [](const PolicyController& p) { return kObsSize + 2 * p.settings().action_history; })
      .def_property_readonly("action_history", [](const PolicyController& p) { return p.settings().action_history; })
      .def_property_readonly("residual_base",
                             [](const PolicyController& p) {
                               return p.settings().residual ? p.settings().residual->params.base : std::string("none");
                             })
      .def_property_readonly("base_action", [](py::object self) {
        const ObjectGuard guard(self);
        return ActionArray(self.cast<PolicyController&>().base_action());
      });

  py::class_<AdaptiveMpcController, Controller>(m, "AdaptiveMpc", py::dynamic_attr())
      .def_property_readonly("estimate", [](py::object self) {
        const ObjectGuard guard(self);
        const AdaptiveMpcController& c = self.cast<AdaptiveMpcController&>();
        return std::make_pair(c.estimate()[0], c.estimate()[1]);
      });

  m.def("controller_names", &ControllerNames);
  m.def(
      "make_controller",
      [](const std::string& name, const std::string& config_file, const std::vector<std::string>& overrides) {
        return MakeController(name, ResolveFromPython(config_file, overrides));
      },
      py::arg("name"), py::arg("config_file"), py::arg("overrides"));
  m.def(
      "load_policy",
      [](const std::string& file, double delay_compensation, double steer_lag, double accel_lag) {
        PolicyParams p;
        p.delay_compensation = delay_compensation;
        p.steer_lag = steer_lag;
        p.accel_lag = accel_lag;
        return LoadLearnedController(file, p);
      },
      py::arg("file"), py::arg("delay_compensation") = 0.0, py::arg("steer_lag") = 0.0, py::arg("accel_lag") = 0.0);
  m.def("evaluate", &Evaluate, py::arg("controller"), py::arg("config_file"), py::arg("overrides"),
        py::arg("path_csv"), py::arg("path_arrays"), py::arg("keep_log"), py::arg("out_dir"));
}

}  // namespace pf::python
