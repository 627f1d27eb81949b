// nn::TwoParts on two threads: the calling thread runs part 0, one persistent
// worker thread runs part 1 (docs/algorithms.md, "Two cores").
//
// The worker is started once and kept: between Runs it spins for a short
// while (within an update step the next Run follows within microseconds)
// and then sleeps on a condition variable, so an idle team costs no CPU.
// Part 1 goes to whichever thread claims it first: the worker as soon as it
// sees the task, or the caller once its own part is done (when the machine
// is busy and the worker has not been scheduled). Either way part 1
// computes the same numbers, so the results never depend on who ran it.
// Running a task allocates nothing (it is passed by reference through a
// plain function pointer). One Run at a time, from one thread. An exception
// thrown by either part is rethrown by Run once both parts have finished.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>

#include "nn/parallel.h"

namespace pf {

class WorkerTeam final : public nn::TwoParts {
 public:
  WorkerTeam();
  ~WorkerTeam() override;
  WorkerTeam(const WorkerTeam&) = delete;
  WorkerTeam& operator=(const WorkerTeam&) = delete;

 protected:
  void RunParts(PartFn fn, void* task) override;

 private:
  void WorkerLoop();

  PartFn fn_ = nullptr;
  void* task_ = nullptr;
  std::exception_ptr worker_error_;
  std::atomic<std::uint64_t> posted_{0};    // tasks handed to the worker
  std::atomic<std::uint64_t> claimed_{0};   // the last task whose part 1 a thread took
  std::atomic<std::uint64_t> finished_{0};  // the last task whose part 1 is done
  std::atomic<bool> worker_asleep_{false};
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::thread worker_;
};

}  // namespace pf
