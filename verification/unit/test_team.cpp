// The thread team (core/threads/team.hpp): every block of a job runs exactly once whatever the
// threads do, and the thread count follows set_threads or the work.
#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "core/threads/team.hpp"

namespace ff {
namespace {

// Many short jobs back to back, so workers arrive late, leave early and find jobs that have
// already ended: each block is counted by the one thread that claimed it (plain stores, so a
// block run twice or by two threads at once shows as a wrong count).
TEST(Team, EveryBlockOfEveryJobRunsOnce) {
  Team& team = Team::shared();
  for (int threads = 1; threads <= 3; ++threads) {
    const int blocks = 7, jobs = 3000;
    std::vector<int> runs(blocks, 0);
    std::vector<int> starts = {0, 1, 5, 7};  // uneven shares for three threads
    for (int j = 0; j < jobs; ++j)
      team.run(threads, blocks, threads == 3 ? starts.data() : nullptr, [&](Claims& claims) {
        for (int b; (b = claims.next()) >= 0; claims.done()) ++runs[b];
      });
    for (int b = 0; b < blocks; ++b) EXPECT_EQ(runs[b], jobs) << "block " << b << ", " << threads << " threads";
  }
}

// More threads than blocks (a small scene at --threads 3): the shares given for three threads
// are dropped for one block each, and every block still runs.
TEST(Team, MoreThreadsThanBlocks) {
  std::vector<int> runs(2, 0);
  const int starts[4] = {0, 1, 1, 2};
  for (int j = 0; j < 500; ++j)
    Team::shared().run(3, 2, starts, [&](Claims& claims) {
      for (int b; (b = claims.next()) >= 0; claims.done()) ++runs[b];
    });
  EXPECT_EQ(runs, (std::vector<int>{500, 500}));
}

TEST(Team, TheCallerAloneRunsEveryBlockInOrder) {
  std::vector<int> order;
  Team::shared().run(1, 5, nullptr, [&](Claims& claims) {
    for (int b; (b = claims.next()) >= 0; claims.done()) order.push_back(b);
  });
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4}));
}

TEST(Team, ThreadCountFollowsTheSettingOrTheWork) {
  const int before = threads_set();
  EXPECT_EQ(threads_for_particles(240), 1) << "a small scene runs on one thread";
  EXPECT_EQ(threads_for_particles(kParticlesPerThread - 1), 1);
  EXPECT_GE(threads_for_particles(64 * kParticlesPerThread), 1);
  EXPECT_LE(threads_for_particles(64 * kParticlesPerThread), threads_available());
  set_threads(3);
  EXPECT_EQ(threads_set(), 3);
  EXPECT_THROW(set_threads(-1), std::invalid_argument);
  set_threads(before);
}

}  // namespace
}  // namespace ff
