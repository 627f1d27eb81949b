// _core.train: the C++ trainer (train/trainer.h) with the GIL released. Like
// `pathfollow train`, Ctrl-C (SIGINT) asks the trainer to write a checkpoint
// and stop; the binding then raises KeyboardInterrupt.
#include <atomic>
#include <csignal>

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

py::dict Train(const std::string& out, const std::string& config_file, const std::vector<std::string>& overrides,
               bool resume, int stop_after_episodes, bool progress_line, bool handle_sigint) {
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
  TrainSummary s;
  bool interrupted = false;
  {
    InterruptScope scope(handle_sigint);
    const ReleasedGil release;
    s = pf::Train(cfg, opts);
    interrupted = g_interrupt.load();
  }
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
        py::arg("stop_after_episodes"), py::arg("progress_line"), py::arg("handle_sigint"));
}

}  // namespace pf::python
