// _core.cli_main: the `pathfollow` command (cli/entry.h) run in this process,
// for `python -m pathfollow` and the wheel's `pathfollow` console script.
// The arguments are bytes (os.fsencode), so any file name reaches the
// command unchanged; it writes to the process's stdout and stderr (file
// descriptors 1 and 2) as the binary does and returns its exit status.
#include <csignal>
#include <mutex>
#include <string>
#include <vector>

#include "bindings.h"
#include "cli/entry.h"
#include "object_lock.h"

namespace pf::python {

namespace {

// The command installs its own SIGINT / SIGTERM handlers (train, sweep) and
// leaves the defaults behind; the caller's handlers (Python's) come back.
class SignalHandlersKept {
 public:
  SignalHandlersKept() {
    sigaction(SIGINT, nullptr, &int_);
    sigaction(SIGTERM, nullptr, &term_);
  }
  ~SignalHandlersKept() {
    sigaction(SIGINT, &int_, nullptr);
    sigaction(SIGTERM, &term_, nullptr);
  }
  SignalHandlersKept(const SignalHandlersKept&) = delete;
  SignalHandlersKept& operator=(const SignalHandlersKept&) = delete;

 private:
  struct sigaction int_ {};
  struct sigaction term_ {};
};

int CliMain(const std::vector<py::bytes>& args) {
  std::vector<std::string> words{"pathfollow"};
  for (const py::bytes& a : args) words.push_back(std::string(a));
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const CallScope call;
  const ReleasedGil release;
  // One command at a time per process: a command keeps process-wide state
  // (its command line for the provenance, its signal handlers). Waited for
  // without the GIL, which the command never takes.
  static std::mutex one_command;
  const std::lock_guard<std::mutex> lock(one_command);
  const SignalHandlersKept kept;
  return cli::Main(static_cast<int>(words.size()), argv.data());
}

}  // namespace

void BindCli(py::module_& m) { m.def("cli_main", &CliMain, py::arg("args")); }

}  // namespace pf::python
