// The state of each run of a sweep, from its folder, and the markers and
// lock a task keeps in DIR/_sweep/state/ (docs/sweeps.md).
#pragma once

#include <string>

#include "sweep/plan.h"

namespace pf {

enum class RunState {
  kNotStarted,   // no checkpoint yet
  kRunning,      // a task holds the run (on this machine)
  kInterrupted,  // a checkpoint, the schedule not finished (or the steps after it)
  kFailed,       // the last attempt failed (see the log)
  kDone,         // trained and every requested step written
};
const char* RunStateName(RunState s);

struct RunStatus {
  RunState state = RunState::kNotStarted;
  int episodes_done = 0;  // rows of progress.csv: the episodes finished so far (a row is appended as each ends)
  std::string failure;    // kFailed: the reason the task recorded
};

RunStatus InspectRun(const std::string& dir, const SweepRun& run);

// One task per run at a time: an flock on DIR/_sweep/state/RUN.lock, held
// while the object lives (the kernel drops it when the process ends, however
// it ends). Throws pf::Error if another task holds the run.
class RunTaskLock {
 public:
  RunTaskLock(const std::string& dir, const SweepRun& run);
  ~RunTaskLock();
  RunTaskLock(const RunTaskLock&) = delete;
  RunTaskLock& operator=(const RunTaskLock&) = delete;

 private:
  int fd_ = -1;
};

// Markers the task writes in DIR/_sweep/state/.
void MarkRunDone(const std::string& dir, const SweepRun& run);
void MarkRunFailed(const std::string& dir, const SweepRun& run, const std::string& why);
void ClearRunFailure(const std::string& dir, const SweepRun& run);

}  // namespace pf
