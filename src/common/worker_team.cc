#include "common/worker_team.h"

#include <chrono>
#include <utility>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define PF_CPU_RELAX() _mm_pause()
#else
#define PF_CPU_RELAX() std::this_thread::yield()
#endif

namespace pf {

namespace {

// How long the worker spins for the next task before it sleeps: longer than
// the gaps inside an update step, short enough that a team idling through
// an episode's simulation does not hold a core.
constexpr auto kWorkerSpin = std::chrono::microseconds(200);
// Spins of the caller waiting for the worker before it starts yielding (the
// worker may share its core with other work).
constexpr int kCallerSpins = 1 << 14;

}  // namespace

WorkerTeam::WorkerTeam() : worker_([this] { WorkerLoop(); }) {}

WorkerTeam::~WorkerTeam() {
  stop_.store(true);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    wake_.notify_one();
  }
  worker_.join();
}

void WorkerTeam::RunParts(PartFn fn, void* task) {
  fn_ = fn;
  task_ = task;
  const std::uint64_t ticket = posted_.fetch_add(1) + 1;  // seq_cst: publishes fn_, task_
  if (worker_asleep_.load()) {
    std::lock_guard<std::mutex> lock(mutex_);
    wake_.notify_one();
  }
  std::exception_ptr mine;
  try {
    fn(task, 0);
  } catch (...) {
    mine = std::current_exception();
  }
  std::uint64_t unclaimed = ticket - 1;
  if (claimed_.compare_exchange_strong(unclaimed, ticket)) {  // the worker has not started: run part 1 here
    try {
      fn(task, 1);
    } catch (...) {
      if (!mine) mine = std::current_exception();
    }
    finished_.store(ticket, std::memory_order_relaxed);
  }
  for (int spins = 0; finished_.load(std::memory_order_acquire) != ticket; ++spins) {
    if (spins < kCallerSpins)
      PF_CPU_RELAX();
    else
      std::this_thread::yield();
  }
  if (mine) std::rethrow_exception(mine);
  if (worker_error_) std::rethrow_exception(std::exchange(worker_error_, nullptr));
}

void WorkerTeam::WorkerLoop() {
  std::uint64_t done = 0;
  for (;;) {
    const auto spin_until = std::chrono::steady_clock::now() + kWorkerSpin;
    int spins = 0;
    while (posted_.load(std::memory_order_acquire) == done && !stop_.load(std::memory_order_relaxed)) {
      PF_CPU_RELAX();
      if ((++spins & 255) == 0 && std::chrono::steady_clock::now() > spin_until) {
        std::unique_lock<std::mutex> lock(mutex_);
        worker_asleep_.store(true);  // seq_cst, before re-reading posted_ (RunParts' order is the mirror)
        wake_.wait(lock, [&] { return posted_.load() != done || stop_.load(); });
        worker_asleep_.store(false);
      }
    }
    if (stop_.load()) return;
    ++done;
    std::uint64_t unclaimed = done - 1;
    if (!claimed_.compare_exchange_strong(unclaimed, done)) continue;  // the caller took part 1
    try {
      fn_(task_, 1);
    } catch (...) {
      worker_error_ = std::current_exception();
    }
    finished_.store(done, std::memory_order_release);
  }
}

}  // namespace pf
