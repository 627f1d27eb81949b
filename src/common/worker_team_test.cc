// WorkerTeam (the two threads of train.threads = 2): each part runs exactly
// once per Run, on two different threads while the worker is awake, the
// results are visible to the caller, and an exception from either part
// reaches the caller with the team still usable.
#include "common/worker_team.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <thread>
#include <vector>

namespace pf {
namespace {

TEST(WorkerTeam, EachPartRunsOncePerRunAndItsWritesAreVisible) {
  WorkerTeam team;
  std::vector<long> sums(2, 0);
  for (int k = 1; k <= 20000; ++k) team.Run([&](int part) { sums[part] += k; });
  const long expected = 20000L * 20001L / 2;
  EXPECT_EQ(sums[0], expected);
  EXPECT_EQ(sums[1], expected);
}

TEST(WorkerTeam, PartsCanRunOnTwoThreads) {
  WorkerTeam team;
  // Part 0 waits (bounded) for part 1 to start: only possible if part 1 runs
  // on the worker at the same time. The worker is awake right after a Run.
  team.Run([](int) {});
  bool concurrent = false;
  for (int attempt = 0; attempt < 100 && !concurrent; ++attempt) {
    std::atomic<bool> one_started{false};
    std::thread::id ids[2];
    team.Run([&](int part) {
      ids[part] = std::this_thread::get_id();
      if (part == 1) {
        one_started = true;
        return;
      }
      for (int spin = 0; spin < 1000000 && !one_started; ++spin) std::this_thread::yield();
    });
    concurrent = one_started && ids[0] != ids[1];
  }
  EXPECT_TRUE(concurrent) << "part 1 never ran on the worker while part 0 ran";
}

TEST(WorkerTeam, ExceptionsReachTheCallerAndTheTeamGoesOn) {
  WorkerTeam team;
  for (int failing = 0; failing < 2; ++failing) {
    EXPECT_THROW(team.Run([&](int part) {
      if (part == failing) throw std::runtime_error("part failed");
    }),
                 std::runtime_error);
    int ran[2] = {0, 0};
    team.Run([&](int part) { ran[part] = 1; });
    EXPECT_EQ(ran[0] + ran[1], 2);
  }
}

TEST(InOrderParts, RunsPartZeroThenPartOne) {
  nn::InOrderParts parts;
  std::vector<int> order;
  parts.Run([&](int part) { order.push_back(part); });
  EXPECT_EQ(order, (std::vector<int>{0, 1}));
}

TEST(SplitRange, CutsAtTheGrainAndCoversEverything) {
  EXPECT_EQ(nn::SplitRange(64, 0).end, 32);
  EXPECT_EQ(nn::SplitRange(64, 1).begin, 32);
  EXPECT_EQ(nn::SplitRange(40, 0).end, 32);  // rounded up to 16
  EXPECT_EQ(nn::SplitRange(12, 0).end, 12);  // part 1 empty
  EXPECT_EQ(nn::SplitRange(12, 1).size(), 0);
  for (long n : {0L, 1L, 15L, 16L, 17L, 100L, 256L}) {
    EXPECT_EQ(nn::SplitRange(n, 0).begin, 0);
    EXPECT_EQ(nn::SplitRange(n, 0).end, nn::SplitRange(n, 1).begin);
    EXPECT_EQ(nn::SplitRange(n, 1).end, n);
    EXPECT_EQ(nn::SplitRange(n, 0).end % 16 == 0 || nn::SplitRange(n, 0).end == n, true);
  }
}

}  // namespace
}  // namespace pf
