#pragma once
// Blocks of a parallel stage shared among the threads of an OpenMP team so that a slow
// core does not set the pace (docs/performance.md, "Two threads at 40,000 grains").
//
// Each thread owns the contiguous range of blocks that schedule(static) would give it and
// works through it from the front, as before. A thread that has finished its own range
// takes blocks from the back of the other threads' ranges, one at a time, until every
// range is empty. On an evenly loaded machine the ranges run out together and (almost)
// nothing moves, so each core keeps the data it had, which is why schedule(dynamic) and
// schedule(guided) lost here: they interleave the blocks of both threads all along. When
// the host runs one vCPU slower, the fast thread takes over the slow one's tail.
//
// Determinism: a block is run exactly once, by one thread, from start to end. Loops whose
// blocks write only their own results (the damping sweep's units, the per-grain passes),
// or data that no other block writes (the contacts stage's segments: each grain's forces
// at its home segment, ContactSchedule), give the same bits whoever runs a block.
//
// A range is one 64-bit word, (front << 32) | back; the owner advances the front and the
// thieves lower the back, both by compare-and-swap on the same word, so the two ends can
// never hand out one block twice.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace polydem {

namespace detail {
/// Testing hook: thread `thread` of a team waits `microseconds` before its share of each
/// tail-stealing loop of the step (the contacts stage, each damping stage, the per-grain
/// passes), so that the others take over its blocks. -1 (the default): no delay. Not
/// thread-safe: set it while no step runs.
void set_tail_stealing_delay(int thread, int microseconds);
/// Blocks taken from another thread's range since the last reset (for tests).
std::size_t tail_stealing_stolen(bool reset = false);
/// TailStealing::run's hooks: the testing delay (a no-op unless a test set it) and the
/// stolen-blocks count.
void tail_stealing_test_delay(int thread);
void tail_stealing_count(std::size_t stolen);
}  // namespace detail

class TailStealing {
 public:
  TailStealing() = default;
  // Scratch of a loop, not state: a copy starts empty (World and ContactSchedule, which
  // hold one, are copied with the simulation).
  TailStealing(const TailStealing&) {}
  TailStealing& operator=(const TailStealing&) { return *this; }

  /// Splits each of `segments` ranges [lo(s), hi(s)) among `threads` threads as
  /// schedule(static) does (the first hi - lo mod threads get one block more). Call before
  /// the parallel region, from the thread that opens it (omp_get_max_threads() threads):
  /// the region's start orders these stores before the team's loads, so the team needs no
  /// barrier of its own before run(). A thread the host holds back at the region's start
  /// then no longer holds up the others: they take its range from the back meanwhile.
  template <class Bounds>
  void assign(std::size_t segments, int threads, Bounds&& bounds) {
    const std::size_t need = segments * static_cast<std::size_t>(threads);
    if (need > capacity_) {
      slot_ = std::make_unique<Slot[]>(need);
      capacity_ = need;
    }
    threads_ = threads;
    for (std::size_t s = 0; s < segments; ++s) {
      const auto [lo, hi] = bounds(s);
      const std::uint64_t n = hi - lo, q = n / static_cast<std::uint64_t>(threads),
                          r = n % static_cast<std::uint64_t>(threads);
      std::uint64_t at = lo;
      for (int t = 0; t < threads; ++t) {
        const std::uint64_t len = q + (static_cast<std::uint64_t>(t) < r ? 1 : 0);
        slot_[s * threads + t].range.store((at << 32) | (at + len), std::memory_order_relaxed);
        at += len;
      }
    }
  }

  /// Thread t's part of segment s: f(block) for its own range front to back, then for the
  /// blocks left at the back of the other ranges. Every range is emptied by whichever
  /// threads run, so a team smaller than planned (a nested region, OMP_DYNAMIC) still
  /// runs every block once; a thread beyond the plan only steals.
  template <class F>
  void run(std::size_t s, int t, F&& f) {
    detail::tail_stealing_test_delay(t);
    Slot* row = &slot_[s * threads_];
    std::uint64_t b;
    if (t < threads_)  // own range, from the front
      while (take(row[t].range, true, b)) f(static_cast<std::size_t>(b));
    std::size_t stolen = 0;
    // The others' tails; the last v is t's own range again, empty by now unless t is
    // beyond the plan (then v runs over every range).
    for (int v = 1; v <= threads_; ++v)
      while (take(row[(t + v) % threads_].range, false, b)) {
        f(static_cast<std::size_t>(b));
        ++stolen;
      }
    detail::tail_stealing_count(stolen);
  }

 private:
  struct alignas(64) Slot {  // one cache line per range: the owners do not share lines
    std::atomic<std::uint64_t> range{0};
  };
  // One block of a range, from its front (the owner) or its back (a thief), into `block`;
  // false when the range is empty. A failed exchange reloads the word and tries again.
  static bool take(std::atomic<std::uint64_t>& range, bool from_front, std::uint64_t& block) {
    std::uint64_t r = range.load(std::memory_order_relaxed);
    while (true) {
      const std::uint64_t front = r >> 32, back = r & 0xffffffffu;
      if (front >= back) return false;
      const std::uint64_t next = from_front ? ((front + 1) << 32) | back : (front << 32) | (back - 1);
      if (range.compare_exchange_weak(r, next, std::memory_order_acq_rel)) {
        block = from_front ? front : back - 1;
        return true;
      }
    }
  }
  std::unique_ptr<Slot[]> slot_;
  std::size_t capacity_ = 0;
  int threads_ = 1;
};

}  // namespace polydem
