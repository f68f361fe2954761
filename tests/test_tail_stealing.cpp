// TailStealing (include/polydem/tail_stealing.hpp): the ranges are planned for a team
// before it starts, and whichever threads actually run must run every block exactly once:
// a team smaller than the plan (a nested region, OMP_DYNAMIC), one larger, or one member
// held back while the others empty its range. (The testing delay that holds a thread back
// at every stealing loop of the step is exercised by
// Damping.BlocksTakenOverFromASlowThreadGiveTheSameBits.)
#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "polydem/tail_stealing.hpp"

namespace polydem {
namespace {

// Runs `team` threads over the segments [lo_s, lo_s + len_s) planned for `planned` threads
// and returns how many times each block of each segment ran.
std::vector<std::vector<int>> run_team(int planned, int team, const std::vector<std::size_t>& len) {
  const std::size_t lo = 5;  // ranges need not start at 0
  TailStealing ts;
  ts.assign(len.size(), planned, [&](std::size_t s) {
    return std::pair<std::uint64_t, std::uint64_t>{lo, lo + len[s]};
  });
  std::vector<std::vector<std::atomic<int>>> hits;
  for (std::size_t n : len) hits.emplace_back(lo + n);
  std::vector<std::thread> threads;
  for (int t = 0; t < team; ++t)
    threads.emplace_back([&, t] {
      for (std::size_t s = 0; s < len.size(); ++s)
        ts.run(s, t, [&](std::size_t b) { hits[s][b].fetch_add(1, std::memory_order_relaxed); });
    });
  for (std::thread& th : threads) th.join();
  std::vector<std::vector<int>> out;
  for (std::size_t s = 0; s < len.size(); ++s) {
    out.emplace_back();
    for (std::size_t b = 0; b < lo + len[s]; ++b) out.back().push_back(hits[s][b].load());
  }
  return out;
}

TEST(TailStealing, EveryBlockRunsOnceWhateverTheTeamAgainstThePlan) {
  const std::vector<std::size_t> len = {0, 1, 7, 64, 1001};
  for (int planned : {1, 2, 3, 4})
    for (int team : {1, 2, 3, 5}) {
      SCOPED_TRACE("planned " + std::to_string(planned) + ", team " + std::to_string(team));
      const auto hits = run_team(planned, team, len);
      for (std::size_t s = 0; s < len.size(); ++s)
        for (std::size_t b = 0; b < hits[s].size(); ++b)
          ASSERT_EQ(hits[s][b], b < 5 ? 0 : 1) << "segment " << s << ", block " << b;
    }
}

TEST(TailStealing, AHeldBackThreadsRangeIsTakenByTheOthers) {
  // Thread 0 takes its first block and is held there (a handshake, not a timed sleep)
  // until thread 1 has finished: thread 1 starts only once thread 0 holds block 0, runs its
  // own range [100, 200) and must then take the rest of thread 0's range, 99 blocks, from
  // the back, and be counted for them.
  detail::tail_stealing_stolen(true);
  TailStealing ts;
  ts.assign(1, 2, [](std::size_t) { return std::pair<std::uint64_t, std::uint64_t>{0, 200}; });
  std::vector<int> by(200, -1);
  std::vector<std::size_t> order;  // thread 1's blocks, in the order it ran them
  std::atomic<bool> holding{false}, done{false};
  std::thread t0([&] {
    ts.run(0, 0, [&](std::size_t b) {
      by[b] = 0;
      if (b != 0) return;
      holding.store(true);
      while (!done.load()) std::this_thread::yield();
    });
  });
  std::thread t1([&] {
    while (!holding.load()) std::this_thread::yield();
    ts.run(0, 1, [&](std::size_t b) {
      by[b] = 1;
      order.push_back(b);
    });
    done.store(true);
  });
  t0.join();
  t1.join();
  EXPECT_EQ(detail::tail_stealing_stolen(true), 99u);
  EXPECT_EQ(by[0], 0);
  for (int b = 1; b < 200; ++b) EXPECT_EQ(by[b], 1) << b;
  ASSERT_EQ(order.size(), 199u);
  for (std::size_t k = 0; k < 100; ++k) EXPECT_EQ(order[k], 100 + k);    // its own, from the front
  for (std::size_t k = 100; k < 199; ++k) EXPECT_EQ(order[k], 199 - k);  // thread 0's, from the back
}

}  // namespace
}  // namespace polydem
