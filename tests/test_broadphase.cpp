// The broadphase (broadphase.hpp): find_candidate_pairs against an independent O(N^2)
// enumeration of the skin-inflated bounding boxes, serial and on the OpenMP threads,
// with and without grains large enough to be kept out of the cell grid (two of them
// overlapping), with fixed grains in the grid (pairs of two immobile grains are skipped).
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <vector>

#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

#include "polydem/broadphase.hpp"
#include "polydem/voronoi.hpp"
#include "test_support.hpp"

using namespace polydem;

namespace {

/// Every pair (i < j, not both immobile) whose boxes, grown by skin/2, overlap, sorted.
std::vector<std::uint64_t> brute_force_pairs(const Grains& g, double skin) {
  struct Box {
    double x0, y0, x1, y1;
  };
  std::vector<Box> b(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    Box x{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), std::numeric_limits<double>::lowest(),
          std::numeric_limits<double>::lowest()};
    for (const Vec2& v : g.world(i)) {
      x.x0 = std::min(x.x0, v.x), x.y0 = std::min(x.y0, v.y);
      x.x1 = std::max(x.x1, v.x), x.y1 = std::max(x.y1, v.y);
    }
    b[i] = {x.x0 - 0.5 * skin, x.y0 - 0.5 * skin, x.x1 + 0.5 * skin, x.y1 + 0.5 * skin};
  }
  std::vector<std::uint64_t> out;
  for (std::uint32_t i = 0; i < g.size(); ++i)
    for (std::uint32_t j = i + 1; j < g.size(); ++j) {
      if (g.motion[i] != Motion::Free && g.motion[j] != Motion::Free) continue;
      if (b[i].x0 <= b[j].x1 && b[j].x0 <= b[i].x1 && b[i].y0 <= b[j].y1 && b[j].y0 <= b[i].y1)
        out.push_back(pair_key(i, j));
    }
  return out;
}

Grains sample(bool with_walls) {
  VoronoiOptions o;
  o.nx = 30;
  o.ny = 25;
  o.width = 0.030;
  o.height = 0.025;
  o.seed = 7;
  o.shrink = 0.97;
  Grains g;
  std::size_t k = 0;
  for (const auto& poly : generate_voronoi(o).grains)  // every 7th grain fixed: immobile pairs skipped
    g.add(poly, 2600.0, 0, (k++ % 7 == 0) ? Motion::Fixed : Motion::Free, {}, 0.0, 1e-7);
  if (with_walls) {  // radius far above 4 x the median: outside the grid
    g.add(test::box({0.015, -0.001}, 0.034, 0.002), 2600.0, 0, Motion::Fixed, {}, 0.0, 1e-7);
    g.add(test::box({-0.001, 0.0125}, 0.002, 0.029), 2600.0, 0, Motion::Fixed, {}, 0.0, 1e-7);
    g.add(test::box({0.015, 0.0125}, 0.010, 0.010), 2600.0, 0, Motion::Free, {}, 0.0, 1e-7);
    g.add(test::box({0.018, 0.0140}, 0.010, 0.010), 2600.0, 0, Motion::Free, {}, 0.0, 1e-7);  // overlaps the last
  }
  return g;
}

}  // namespace

TEST(Broadphase, CandidatesEqualBruteForceSerialAndThreaded) {
  for (bool walls : {false, true}) {
    const Grains g = sample(walls);
    const double skin = 2e-4;
    const std::vector<std::uint64_t> expected = brute_force_pairs(g, skin);
    ASSERT_GT(expected.size(), 2 * g.size()) << "a dense sample has ~3 candidates per grain";
    if (walls) {  // the two large free boxes are a candidate pair
      const auto n = static_cast<std::uint32_t>(g.size());
      EXPECT_TRUE(std::binary_search(expected.begin(), expected.end(), pair_key(n - 2, n - 1)));
    }
    EXPECT_EQ(find_candidate_pairs(g, skin, false), expected) << "walls " << walls;
#ifdef POLYDEM_HAVE_OPENMP
    for (int threads : {2, 3, 7}) {
      test::ThreadCount team(threads);
      EXPECT_EQ(find_candidate_pairs(g, skin, true), expected) << "walls " << walls << ", threads " << threads;
    }
#endif
  }
}
