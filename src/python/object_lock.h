// The per-object locks of the Python module (docs/reliability.md, "The
// Python package: threads and bad calls"): the calls on one object are
// serialised, whichever threads make them.
//
// The rule that keeps a lock and the GIL from deadlocking: a thread never
// waits for an object's lock while it holds the GIL. LockReleasingGil tries
// the lock with the GIL held (the usual, uncontended case costs nothing
// more), and only if another thread has it waits with the GIL released.
// A thread holding an object's lock may release and retake the GIL (a
// VectorEnv step, an evaluation), since no thread waits for the lock with
// the GIL.
//
// Releasing and retaking the GIL goes through ReleasedGil and HeldGil, not
// pybind11's guards: when the interpreter exits while a daemon thread is in
// C++ without the GIL, CPython 3.11 ends that thread (pthread_exit) as it
// retakes the GIL, and the forced unwind through a C++ destructor aborts the
// process ("terminate called without an active exception"). Instead, once
// the interpreter has begun to exit (BeforeInterpreterExit, an atexit
// handler), such a thread never re-enters Python: it sleeps until the
// process ends.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "bindings.h"
#include "common/error.h"

namespace pf::python {

namespace gil_detail {
struct ExitState {
  std::mutex mutex;
  std::condition_variable retaken;
  bool exiting = false;
  std::thread::id exiting_thread;
  int retaking = 0;  // threads between the check below and holding the GIL
};
inline ExitState& State() {
  static ExitState* s = new ExitState();  // never destroyed: used until the process ends
  return *s;
}
// With s.mutex held: after the interpreter began to exit, a thread other
// than the exiting one sleeps for good; else it is counted as retaking.
inline void BeginRetake(std::unique_lock<std::mutex>& lock) {
  ExitState& s = State();
  if (s.exiting && std::this_thread::get_id() != s.exiting_thread) {
    lock.unlock();
    for (;;) std::this_thread::sleep_for(std::chrono::hours(1));
  }
  ++s.retaking;
}
inline void EndRetake() {
  ExitState& s = State();
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    --s.retaking;
  }
  s.retaken.notify_all();
}
}  // namespace gil_detail

// Releases the GIL for its lifetime (the calling thread must hold it).
class ReleasedGil {
 public:
  ReleasedGil() : state_(PyEval_SaveThread()) {}
  ~ReleasedGil() {
    {
      std::unique_lock<std::mutex> lock(gil_detail::State().mutex);
      gil_detail::BeginRetake(lock);
    }
    PyEval_RestoreThread(state_);
    gil_detail::EndRetake();
  }
  ReleasedGil(const ReleasedGil&) = delete;
  ReleasedGil& operator=(const ReleasedGil&) = delete;

 private:
  PyThreadState* state_;
};

// Holds the GIL for its lifetime, from a thread that may not hold it.
class HeldGil {
 public:
  HeldGil() {
    if (PyGILState_Check()) {  // already held by this thread: nothing to wait for
      state_ = PyGILState_Ensure();
      return;
    }
    {
      std::unique_lock<std::mutex> lock(gil_detail::State().mutex);
      gil_detail::BeginRetake(lock);
    }
    state_ = PyGILState_Ensure();
    gil_detail::EndRetake();
  }
  ~HeldGil() { PyGILState_Release(state_); }
  HeldGil(const HeldGil&) = delete;
  HeldGil& operator=(const HeldGil&) = delete;

 private:
  PyGILState_STATE state_;
};

// The atexit handler (registered by the module, called with the GIL held
// before the interpreter finalises): from now on no other thread re-enters
// Python from C++, and those already retaking the GIL get it first.
inline void BeforeInterpreterExit() {
  gil_detail::ExitState& s = gil_detail::State();
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    s.exiting = true;
    s.exiting_thread = std::this_thread::get_id();
  }
  const ReleasedGil release;
  std::unique_lock<std::mutex> lock(s.mutex);
  s.retaken.wait(lock, [&s] { return s.retaking == 0; });
}

// Call with the GIL held; returns with the GIL held and `m` locked.
inline std::unique_lock<std::mutex> LockReleasingGil(std::mutex& m) {
  std::unique_lock<std::mutex> lock(m, std::try_to_lock);
  if (!lock.owns_lock()) {
    const ReleasedGil release;
    lock.lock();
  }
  return lock;
}

// The lock of an object whose C++ class is the core's (a Controller): held
// in the Python object's __dict__ as a _core._ObjectLock, created on first
// use (under the GIL, so by one thread). The returned handle keeps it alive
// for the call, whatever happens to the attribute meanwhile.
struct ObjectLock {
  std::mutex mutex;
};

inline py::object ObjectLockOf(py::handle self) {
  constexpr const char* kAttr = "_pathfollow_lock";
  py::object lock = py::getattr(self, kAttr, py::none());
  if (lock.is_none()) {
    lock = py::cast(new ObjectLock(), py::return_value_policy::take_ownership);
    py::setattr(self, kAttr, lock);
  }
  if (!py::isinstance<ObjectLock>(lock)) throw Error(std::string(kAttr) + " of this object was replaced; do not assign it");
  return lock;
}

// Locks `self`'s ObjectLock (see LockReleasingGil) for as long as it lives.
class ObjectGuard {
 public:
  explicit ObjectGuard(py::handle self)
      : handle_(ObjectLockOf(self)), lock_(LockReleasingGil(handle_.cast<ObjectLock&>().mutex)) {}

 private:
  py::object handle_;
  std::unique_lock<std::mutex> lock_;
};

// Binds _core._ObjectLock (never made from Python) and registers
// BeforeInterpreterExit with atexit.
inline void BindObjectLock(py::module_& m) {
  py::class_<ObjectLock>(m, "_ObjectLock");
  py::module_::import("atexit").attr("register")(py::cpp_function(&BeforeInterpreterExit));
}

}  // namespace pf::python
