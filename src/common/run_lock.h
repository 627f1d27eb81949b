// One writer per run folder, and clean-up after crashed writers
// (docs/reliability.md).
//
// RunLock takes an exclusive advisory lock (flock) on DIR/.lock and writes
// the holder's pid into it; the lock is held until the RunLock is destroyed
// (or the process ends, however it ends: the kernel drops flock locks with
// the last descriptor, so a crash never leaves a folder locked). The .lock
// file itself stays; only the flock on it counts.
#pragma once

#include <string>

namespace pf {

class RunLock {
 public:
  // Throws pf::Error "DIR is in use by process PID" at once (no waiting) if
  // another process, or another RunLock of this process, holds DIR's lock.
  explicit RunLock(const std::string& dir);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

 private:
  int fd_ = -1;
};

// The one writer of an output folder (eval, compare, robustness): creates
// DIR, holds its RunLock while the object lives (a second command writing
// into DIR fails at once with "DIR is in use by process PID"), and then
// removes what an earlier writer left there with `clear`, which removes the
// folder's completion file first.
class OutputFolderLock {
 public:
  OutputFolderLock(const std::string& dir, void (*clear)(const std::string& dir));

 private:
  static const std::string& Created(const std::string& dir);
  RunLock lock_;
};

// Removes the temporary files of interrupted atomic writes (WriteFileAtomic's
// "NAME.tmp.PID") in `dir` and its subfolders whose writer is gone: PID is
// not a live process, or is this process (whose atomic writes never leave
// one behind while it runs). Call it while holding the folder's RunLock.
// Returns the number of files removed.
int RemoveStaleTempFiles(const std::string& dir);

}  // namespace pf
