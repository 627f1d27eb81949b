#include "sweep/run_state.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/io.h"
#include "config/toml_file.h"
#include "train/trainer.h"

namespace pf {

namespace {

namespace fs = std::filesystem;

std::string StateFile(const std::string& dir, const SweepRun& run, const char* what) {
  return SweepMetaDir(dir) + "/state/" + run.name + "." + what;
}

}  // namespace

const char* RunStateName(RunState s) {
  switch (s) {
    case RunState::kNotStarted: return "not started";
    case RunState::kRunning: return "running";
    case RunState::kInterrupted: return "interrupted";
    case RunState::kFailed: return "failed";
    case RunState::kDone: return "done";
  }
  return "?";
}

namespace {

// Episodes in progress.csv (rows after the header); 0 if there is none.
int ProgressRows(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return 0;
  int lines = 0;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) ++lines;
  return lines > 0 ? lines - 1 : 0;
}

// Whether a task holds the run's lock (a shared lock cannot be had).
bool TaskHoldsRun(const std::string& lock_file) {
  const int fd = ::open(lock_file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // also drops the shared lock if it was taken
  return held;
}

}  // namespace

RunTaskLock::RunTaskLock(const std::string& dir, const SweepRun& run) {
  const std::string file = StateFile(dir, run, "lock");
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(file + ": cannot open: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    throw Error("run " + run.name + " of " + dir + " is being run by another task");
  }
}

RunTaskLock::~RunTaskLock() {
  if (fd_ >= 0) ::close(fd_);
}

RunStatus InspectRun(const std::string& dir, const SweepRun& run) {
  RunStatus s;
  const std::string run_dir = SweepRunDir(dir, run);
  s.episodes_done = ProgressRows(run_dir + "/progress.csv");
  if (FileExists(StateFile(dir, run, "done"))) {
    s.state = RunState::kDone;
  } else if (FileExists(StateFile(dir, run, "failed"))) {
    s.state = RunState::kFailed;
    s.failure = ReadFile(StateFile(dir, run, "failed"));
    while (!s.failure.empty() && s.failure.back() == '\n') s.failure.pop_back();
  } else if (TaskHoldsRun(StateFile(dir, run, "lock"))) {
    s.state = RunState::kRunning;
  } else if (FileExists(run_dir + "/" + kCheckpointFileName)) {
    s.state = RunState::kInterrupted;
  }
  return s;
}

void MarkRunDone(const std::string& dir, const SweepRun& run) {
  ClearRunFailure(dir, run);
  WriteFileAtomic(StateFile(dir, run, "done"), "done\n");
}

void MarkRunFailed(const std::string& dir, const SweepRun& run, const std::string& why) {
  WriteFileAtomic(StateFile(dir, run, "failed"), why + "\n");
}

void ClearRunFailure(const std::string& dir, const SweepRun& run) {
  std::error_code ec;
  fs::remove(StateFile(dir, run, "failed"), ec);
}

}  // namespace pf
