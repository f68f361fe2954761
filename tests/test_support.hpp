#pragma once
// Shapes and worlds shared by the tests.
#include <cmath>
#include <cstdint>
#include <vector>

#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

#include "polydem/damping.hpp"
#include "polydem/vec2.hpp"
#include "polydem/world.hpp"

namespace polydem::test {

inline std::vector<Vec2> box(Vec2 c, double w, double h, double angle = 0.0) {
  std::vector<Vec2> v = {{-w / 2, -h / 2}, {w / 2, -h / 2}, {w / 2, h / 2}, {-w / 2, h / 2}};
  for (Vec2& p : v) p = c + rotate(p, angle);
  return v;
}

inline std::vector<Vec2> regular(Vec2 c, double r, int n, double angle = 0.0) {
  std::vector<Vec2> v;
  for (int k = 0; k < n; ++k) {
    const double a = angle + 2.0 * M_PI * k / n;
    v.push_back(c + Vec2{r * std::cos(a), r * std::sin(a)});
  }
  return v;
}

/// splitmix64: a tiny, portable generator for test data.
struct SplitMix {
  std::uint64_t s;
  explicit SplitMix(std::uint64_t seed) : s(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
};

inline Material elastic_material(double kn = 1e8, double mu = 0.0) {
  Material m;
  m.density = 2600.0;
  m.contact.kn = kn;
  m.contact.kt = 0.33 * kn;
  m.contact.mu = mu;
  m.contact.gamma_n = 0.0;
  m.contact.gamma_t = 0.0;
  return m;
}

/// elastic_material with the paper's damping, t_r / t_s = 0.1 (gamma_n = 10 / t_s,
/// gamma_t = 0.33 gamma_n), t_s = sqrt(m / k_n) for a grain of 1 mm^2 (written to ts).
inline Material damped_material(double kn, double mu, double& ts) {
  Material m = elastic_material(kn, mu);
  ts = std::sqrt(m.density * 1e-6 / m.contact.kn);
  m.contact.gamma_n = 1.0 / (0.1 * ts);
  m.contact.gamma_t = 0.33 * m.contact.gamma_n;
  return m;
}

/// Whether the build runs OpenMP threads. Without them every "thread count" runs on one
/// thread, so a comparison of thread counts could not fail: such tests skip
/// (POLYDEM_SKIP_WITHOUT_THREADS), and those that check more skip only that part.
#ifdef POLYDEM_HAVE_OPENMP
inline constexpr bool kHaveThreads = true;
#else
inline constexpr bool kHaveThreads = false;
#endif
#define POLYDEM_SKIP_WITHOUT_THREADS() \
  if (::polydem::test::kHaveThreads) { \
  } else                               \
    GTEST_SKIP() << "built without OpenMP: one thread only"

/// OpenMP's thread count for a scope, restored at its end (also when an assertion leaves
/// the test early), so that one test cannot change the threads of the next.
class ThreadCount {
 public:
  explicit ThreadCount(int threads) {
#ifdef POLYDEM_HAVE_OPENMP
    before_ = omp_get_max_threads();
    omp_set_num_threads(threads);
#else
    (void)threads;
#endif
  }
  ~ThreadCount() {
#ifdef POLYDEM_HAVE_OPENMP
    omp_set_num_threads(before_);
#endif
  }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;

 private:
  [[maybe_unused]] int before_ = 1;
};

/// The force order's segment size for a scope (detail::set_force_segment_pairs; 0: the
/// default).
struct SegmentPairs {
  explicit SegmentPairs(std::size_t n) { detail::set_force_segment_pairs(n); }
  ~SegmentPairs() { detail::set_force_segment_pairs(0); }
  SegmentPairs(const SegmentPairs&) = delete;
  SegmentPairs& operator=(const SegmentPairs&) = delete;
};

}  // namespace polydem::test
