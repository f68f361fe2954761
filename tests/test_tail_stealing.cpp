// TailStealing (include/polydem/tail_stealing.hpp): the ranges are planned for a team
// before it starts, and whichever threads actually run must run every block exactly once:
// a team smaller than the plan (a nested region, OMP_DYNAMIC), one larger, or one member
// held back while the others empty its range.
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
  // Thread 0 sleeps 20 ms before its share (the testing hook); thread 1 runs its 100
  // trivial blocks in microseconds and then has all that time to empty thread 0's range
  // from the back. Every block still runs once (above); here thread 1 must have taken
  // thread 0's blocks, and they must be the ones at the back of its range.
  detail::tail_stealing_stolen(true);
  detail::set_tail_stealing_delay(0, 20000);
  TailStealing ts;
  ts.assign(1, 2, [](std::size_t) { return std::pair<std::uint64_t, std::uint64_t>{0, 200}; });
  std::vector<int> by(200, -1);
  std::thread t0([&] { ts.run(0, 0, [&](std::size_t b) { by[b] = 0; }); });
  std::thread t1([&] { ts.run(0, 1, [&](std::size_t b) { by[b] = 1; }); });
  t0.join();
  t1.join();
  detail::set_tail_stealing_delay(-1, 0);
  const std::size_t stolen = detail::tail_stealing_stolen(true);
  EXPECT_GT(stolen, 0u);
  std::size_t taken = 0;
  for (int b = 0; b < 100; ++b) taken += by[b] == 1 ? 1 : 0;
  EXPECT_EQ(taken, stolen);
  for (int b = 100; b < 200; ++b) EXPECT_EQ(by[b], 1) << b;  // thread 1's own range
  // Thread 0 worked from its front, thread 1 from its back: thread 0's blocks come first.
  for (int b = 1; b < 100; ++b) EXPECT_FALSE(by[b - 1] == 1 && by[b] == 0) << b;
}

}  // namespace
}  // namespace polydem
