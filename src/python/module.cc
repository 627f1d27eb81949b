// pathfollow._core: see bindings.h.
#include "bindings.h"

#include <exception>
#include <string>
#include <string_view>

#include "common/arithmetic.h"
#include "common/error.h"
#include "env/env.h"

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  m.doc() = "pathfollow's C++ core (use the pathfollow package, docs/python.md)";
  // A module compiled for an ISA this CPU lacks: an ImportError with one
  // line, before anything runs the missing instructions.
  if (const std::string cpu = pf::CpuSupportError(); !cpu.empty()) throw py::import_error(cpu);
  // Every pf::Error (bad config, path, policy file, action) arrives as
  // pathfollow.Error with the same one-line message the CLI prints. A
  // message is UTF-8 except where it quotes a user's bytes (a file name, a
  // key): those that are not UTF-8 appear as \xNN escapes rather than
  // emptying the message.
  // The type as a plain pointer: the module holds it until the process
  // ends, and no static py::object is destroyed after the interpreter.
  static PyObject* error = py::exception<pf::Error>(m, "Error", PyExc_ValueError).ptr();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const pf::Error& e) {
      const std::string_view what = e.what();
      PyObject* text = PyUnicode_DecodeUTF8(what.data(), static_cast<Py_ssize_t>(what.size()), "backslashreplace");
      if (!text) return;  // out of memory: that error is already set
      PyErr_SetObject(error, text);
      Py_DECREF(text);
    }
  });
  m.attr("__version__") = PATHFOLLOW_VERSION;
  {
    const pf::BuildArithmetic& a = pf::ThisBuildArithmetic();
    py::dict arithmetic;
    arithmetic["isa"] = a.isa;
    arithmetic["compiler"] = a.compiler;
    arithmetic["eigen"] = a.eigen;
    arithmetic["simd"] = a.simd;
    arithmetic["fingerprint"] = a.fingerprint;
    m.attr("ARITHMETIC") = arithmetic;  // the build's arithmetic (docs/arithmetic.md)
  }
  m.attr("OBS_SIZE") = pf::kObsSize;
  m.attr("ACTION_SIZE") = pf::kActionSize;
  m.attr("LOOKAHEAD_WAYPOINTS") = pf::kLookaheadWaypoints;
  py::list reasons;
  for (pf::EndReason r : {pf::EndReason::kNone, pf::EndReason::kCteExceeded, pf::EndReason::kStopped,
                          pf::EndReason::kPathCompleted, pf::EndReason::kTimeLimit})
    reasons.append(pf::EndReasonName(r));
  m.attr("END_REASONS") = reasons;  // indexed by the end_reason codes of VectorEnv
  pf::python::BindEnv(m);
  pf::python::BindControl(m);
  pf::python::BindTrain(m);
  pf::python::BindCli(m);
  pf::python::BindPolicyFile(m);
}
