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
// pybind11's guards, and every call that releases it is a CallScope. When
// the interpreter exits while a daemon thread is inside such a call,
// CPython 3.11 ends that thread (pthread_exit) as it retakes the GIL, and
// the forced unwind through C++ frames aborts or crashes the process. So
// the exit (BeforeInterpreterExit, an atexit handler) first waits, with the
// GIL released, until every such call has returned to Python or reached a
// point where it would retake the GIL, or the next step of an evaluation;
// there the thread sleeps until the process ends instead of re-entering
// Python. The wait lasts at most a step (a VectorEnv step, a controller's
// act, a Python callable's act); a training run stops after its episode,
// with a checkpoint, as on Ctrl-C.
#pragma once

#include <atomic>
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
  std::condition_variable changed;
  std::atomic<bool> exiting_now{false};  // `exiting`, for a check without the mutex
  bool exiting = false;
  std::thread::id exiting_thread;
  int calls = 0;   // CallScopes alive
  int parked = 0;  // of them, asleep for good
};
inline ExitState& State() {
  static ExitState* s = new ExitState();  // never destroyed: used until the process ends
  return *s;
}
// Before retaking the GIL: after the exit began, a thread other than the
// exiting one sleeps for good.
inline void ParkIfExiting() {
  ExitState& s = State();
  if (!s.exiting_now.load(std::memory_order_acquire)) return;
  std::unique_lock<std::mutex> lock(s.mutex);
  if (!s.exiting || std::this_thread::get_id() == s.exiting_thread) return;
  ++s.parked;
  lock.unlock();
  s.changed.notify_all();
  for (;;) std::this_thread::sleep_for(std::chrono::hours(1));
}
}  // namespace gil_detail

// A binding call that releases the GIL (or runs Python callables from a
// thread without it); construct it with the GIL held, first thing. A thread
// counts once, however deep its scopes nest (an evaluation waiting for its
// controller's lock, a callable that evaluates), as it parks once.
class CallScope {
 public:
  CallScope() {
    if (depth()++ > 0) return;
    const std::lock_guard<std::mutex> lock(gil_detail::State().mutex);
    ++gil_detail::State().calls;
  }
  ~CallScope() {
    if (--depth() > 0) return;
    gil_detail::ExitState& s = gil_detail::State();
    {
      const std::lock_guard<std::mutex> lock(s.mutex);
      --s.calls;
    }
    s.changed.notify_all();
  }
  CallScope(const CallScope&) = delete;
  CallScope& operator=(const CallScope&) = delete;

 private:
  static int& depth() {
    thread_local int d = 0;
    return d;
  }
};

// Releases the GIL for its lifetime (the calling thread must hold it).
class ReleasedGil {
 public:
  ReleasedGil() : state_(PyEval_SaveThread()) {}
  ~ReleasedGil() {
    gil_detail::ParkIfExiting();
    PyEval_RestoreThread(state_);
  }
  ReleasedGil(const ReleasedGil&) = delete;
  ReleasedGil& operator=(const ReleasedGil&) = delete;

 private:
  PyThreadState* state_;
};

// Holds the GIL for its lifetime, from a thread that may not hold it (a
// Python callable driven by the harness, inside a CallScope).
class HeldGil {
 public:
  HeldGil() {
    if (!PyGILState_Check()) gil_detail::ParkIfExiting();
    state_ = PyGILState_Ensure();
  }
  ~HeldGil() { PyGILState_Release(state_); }
  HeldGil(const HeldGil&) = delete;
  HeldGil& operator=(const HeldGil&) = delete;

 private:
  PyGILState_STATE state_;
};

// The atexit handler (registered by the module, called with the GIL held
// before the interpreter finalises): see above.
inline void BeforeInterpreterExit() {
  gil_detail::ExitState& s = gil_detail::State();
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    s.exiting = true;
    s.exiting_thread = std::this_thread::get_id();
    s.exiting_now.store(true, std::memory_order_release);
  }
  PyThreadState* const self = PyEval_SaveThread();
  {
    std::unique_lock<std::mutex> lock(s.mutex);
    s.changed.wait(lock, [&s] { return s.calls == s.parked; });
  }
  PyEval_RestoreThread(self);
}

// Call with the GIL held; returns with the GIL held and `m` locked.
// While it waits, it parks if the interpreter exits (the holder may have
// parked with the lock).
inline std::unique_lock<std::timed_mutex> LockReleasingGil(std::timed_mutex& m) {
  std::unique_lock<std::timed_mutex> lock(m, std::try_to_lock);
  if (!lock.owns_lock()) {
    const CallScope call;
    const ReleasedGil release;
    while (!lock.try_lock_for(std::chrono::milliseconds(20))) gil_detail::ParkIfExiting();
  }
  return lock;
}

// The lock of an object whose C++ class is the core's (a Controller): held
// in the Python object's __dict__ as a _core._ObjectLock, created on first
// use (under the GIL, so by one thread). The returned handle keeps it alive
// for the call, whatever happens to the attribute meanwhile.
struct ObjectLock {
  std::timed_mutex mutex;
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
  std::unique_lock<std::timed_mutex> lock_;
};

// Binds _core._ObjectLock (never made from Python) and registers
// BeforeInterpreterExit with atexit.
inline void BindObjectLock(py::module_& m) {
  py::class_<ObjectLock>(m, "_ObjectLock");
  py::module_::import("atexit").attr("register")(py::cpp_function(&BeforeInterpreterExit));
}

}  // namespace pf::python
