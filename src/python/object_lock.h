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
#pragma once

#include <mutex>

#include "bindings.h"
#include "common/error.h"

namespace pf::python {

// Call with the GIL held; returns with the GIL held and `m` locked.
inline std::unique_lock<std::mutex> LockReleasingGil(std::mutex& m) {
  std::unique_lock<std::mutex> lock(m, std::try_to_lock);
  if (!lock.owns_lock()) {
    py::gil_scoped_release release;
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

// Binds _core._ObjectLock (never made from Python).
inline void BindObjectLock(py::module_& m) { py::class_<ObjectLock>(m, "_ObjectLock"); }

}  // namespace pf::python
