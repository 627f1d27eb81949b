// Runs independent jobs on a few worker threads. Each job writes only its
// own result slot, so the results do not depend on the number of workers
// or on their timing. The first pf::Error a job throws stops the remaining
// jobs and is rethrown to the caller.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/error.h"

namespace pf {

// Calls job(index, worker) for index in [0, jobs); worker in [0, threads)
// names the thread, for per-worker state (an environment, a controller).
inline void ParallelFor(std::size_t jobs, int threads, const std::function<void(std::size_t, int)>& job) {
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  std::string first_error;
  auto work = [&](int worker) {
    for (std::size_t j; (j = next.fetch_add(1)) < jobs;) {
      try {
        job(j, worker);
      } catch (const Error& e) {
        std::lock_guard<std::mutex> lock(mu);
        if (first_error.empty()) first_error = e.what();
        next = jobs;
      }
    }
  };
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(std::max<std::size_t>(jobs, 1))));
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(work, t);
  work(0);
  for (std::thread& t : pool) t.join();
  if (!first_error.empty()) throw Error(first_error);
}

}  // namespace pf
