// _core.train: the C++ trainer (train/trainer.h) with the GIL released. Like
// `pathfollow train`, Ctrl-C (SIGINT) asks the trainer to write a checkpoint
// and stop; the binding then raises KeyboardInterrupt. A callback is one of
// the trainer's observers (train/train_observer.h): it takes the GIL for
// each call and gives it back.
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <memory>

#include "train/trainer.h"
#include "bindings.h"
#include "object_lock.h"
#include "common/error.h"
#include "common/io.h"

namespace pf::python {

namespace {

std::atomic<bool> g_interrupt{false};

extern "C" void OnTrainInterrupt(int) { g_interrupt.store(true); }

// Installs OnTrainInterrupt for SIGINT while alive and puts the previous
// handler (Python's) back afterwards.
class InterruptScope {
 public:
  explicit InterruptScope(bool active) : active_(active) {
    g_interrupt.store(false);
    if (!active_) return;
    struct sigaction sa {};
    sa.sa_handler = OnTrainInterrupt;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &previous_);
  }
  ~InterruptScope() {
    if (active_) sigaction(SIGINT, &previous_, nullptr);
  }
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  bool active_;
  struct sigaction previous_ {};
};

// A CSV cell as Python sees it: an int, a float, a str, or None if empty.
py::object CellValue(const std::string& text) {
  if (text.empty()) return py::none();
  const char* c = text.c_str();
  char* end = nullptr;
  errno = 0;
  const long long i = std::strtoll(c, &end, 10);
  if (end == c + text.size() && errno == 0) return py::int_(i);
  errno = 0;
  const double d = std::strtod(c, &end);
  if (end == c + text.size() && errno == 0) return py::float_(d);
  return py::str(text);
}

// train(callback=f): f(row) after each episode ({"kind": "episode", the
// progress.csv columns}) and validation ({"kind": "validation", the
// validation.csv columns, "mean_return", "mean_steps"}). f returning False
// stops the run with a checkpoint; an exception in f does too, and is
// raised again once Train has returned.
class CallbackObserver : public TrainObserver {
 public:
  explicit CallbackObserver(py::object f) : f_(std::move(f)) {}
  bool OnEpisode(const LogRow& row) override { return Call(row, "episode"); }
  bool OnValidation(const LogRow& row) override { return Call(row, "validation"); }
  // Raises the callback's exception, if it raised one (with the GIL held).
  void RaiseIfFailed() {
    if (error_) {
      py::error_already_set e = std::move(*error_);
      error_.reset();
      throw e;
    }
  }

 private:
  bool Call(const LogRow& row, const char* kind) {
    if (error_) return false;
    const HeldGil gil;
    try {
      py::dict d;
      d["kind"] = kind;
      for (std::size_t i = 0; i < row.names.size() && i < row.values.size(); ++i)
        d[py::str(row.names[i])] = CellValue(row.values[i]);
      const py::object r = f_(d);
      return !(py::isinstance<py::bool_>(r) && !r.cast<bool>());
    } catch (py::error_already_set& e) {
      error_ = std::make_unique<py::error_already_set>(std::move(e));
      return false;
    }
  }
  py::object f_;
  std::unique_ptr<py::error_already_set> error_;
};

py::dict Train(const std::string& out, const std::string& config_file, const std::vector<std::string>& overrides,
               bool resume, int stop_after_episodes, bool progress_line, bool handle_sigint, py::object callback) {
  const CallScope call;  // releases the GIL (object_lock.h)
  TrainOptions opts;
  opts.run_dir = out;
  opts.resume = resume;
  opts.progress_line = progress_line;
  opts.stop_after_episodes = stop_after_episodes;
  opts.interrupt = &g_interrupt;
  Config cfg;
  if (resume) {
    if (!config_file.empty() || !overrides.empty())
      throw Error("train(resume=True): the run's own config.toml is used; config and overrides are not allowed");
    if (!HoldsCheckpoint(out)) throw Error(out + ": no " + std::string(kCheckpointFileName) + " to resume from");
    cfg = LoadRunConfig(out);
  } else {
    cfg = ResolveFromPython(config_file, overrides);
  }
  std::unique_ptr<CallbackObserver> observer;
  if (!callback.is_none()) {
    observer = std::make_unique<CallbackObserver>(callback);
    opts.observers.push_back(observer.get());
  }
  TrainSummary s;
  bool interrupted = false;
  {
    InterruptScope scope(handle_sigint);
    const ReleasedGil release;
    s = pf::Train(cfg, opts);
    interrupted = g_interrupt.load();
  }
  if (observer) observer->RaiseIfFailed();
  if (interrupted && !s.finished) {
    PyErr_SetString(PyExc_KeyboardInterrupt,
                    ("training interrupted; checkpoint saved; continue with pathfollow.train(\"" + out +
                     "\", resume=True)")
                        .c_str());
    throw py::error_already_set();
  }
  py::dict d;
  d["episodes_done"] = s.episodes_done;
  d["total_steps"] = s.total_steps;
  d["finished"] = s.finished;
  d["wall_seconds"] = s.wall_seconds;
  d["policy_file"] = s.policy_file;
  d["selection"] = s.selection;
  d["checkpoints_written"] = s.checkpoints_written;
  return d;
}

}  // namespace

void BindTrain(py::module_& m) {
  // When the interpreter exits during a run in a daemon thread, the run
  // stops after its episode with a checkpoint, as on Ctrl-C (registered
  // after BindControl's handler, so atexit calls it first).
  py::module_::import("atexit").attr("register")(py::cpp_function([] { g_interrupt.store(true); }));
  m.def("train", &Train, py::arg("out"), py::arg("config_file"), py::arg("overrides"), py::arg("resume"),
        py::arg("stop_after_episodes"), py::arg("progress_line"), py::arg("handle_sigint"),
        py::arg("callback") = py::none());
}

}  // namespace pf::python
