// The contacts stage's use of the overlap kernel's vector lanes (World::contacts_stage,
// intersect_convex_batch): what it gives the lanes, how full it keeps them, and its
// energy books over chunks that run across blocks. The overlaps themselves are the
// kernel's, pair by pair (tests/test_overlap.cpp), and the state is the same whatever the
// chunks (the thread and leave-out comparisons of test_apart_pairs.cpp and
// test_determinism.cpp, whose chunks differ).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "polydem/overlap.hpp"
#include "polydem/world.hpp"
#include "test_support.hpp"

using namespace polydem;

TEST(OverlapLanes, TheBatchCountsItsPassesAndThePairsItGaveThem) {
  if (!detail::overlap_batch_lanes()) GTEST_SKIP() << "no AVX-512 lanes: the batch is the pair-by-pair loop";
  // Nine hexagon pairs for the lanes and two with a 12-gon for the general path: two
  // passes (eight pairs, then one padded to eight), nine pairs in them.
  std::vector<std::vector<Vec2>> polys;
  for (int k = 0; k < 11; ++k) {
    polys.push_back(test::regular({0.0, 0.0}, 1.0, 6, 0.1 * k));
    polys.push_back(test::regular({1.5, 0.05 * k}, 1.0, (k == 3 || k == 7) ? 12 : 6));
  }
  std::vector<OverlapQuery> q;
  for (int k = 0; k < 11; ++k) q.push_back({polys[2 * k], polys[2 * k + 1]});
  std::vector<Overlap> out(q.size());
  std::unique_ptr<bool[]> hit(new bool[q.size()]);
  OverlapLaneCounts counts;
  intersect_convex_batch(q, out.data(), hit.get(), &counts);
  EXPECT_EQ(counts.passes, 2u);
  EXPECT_EQ(counts.pairs, 9u);
  // The counts add up over calls: eight pairs, six of them for the lanes, one pass.
  intersect_convex_batch(std::span<const OverlapQuery>(q.data(), 8), out.data(), hit.get(), &counts);
  EXPECT_EQ(counts.passes, 3u);
  EXPECT_EQ(counts.pairs, 15u);  // pairs 3 and 7 are not for the lanes
  for (int k = 0; k < 11; ++k) EXPECT_TRUE(hit[k]) << k;
  EXPECT_TRUE(fits_overlap_lanes(3, 8));
  EXPECT_FALSE(fits_overlap_lanes(9, 6));
  EXPECT_FALSE(fits_overlap_lanes(6, 2));
}

namespace {

// A square lattice of slightly overlapping free grains, 30 x 30: hexagons with a 12-gon
// every eleventh grain.
World lattice() {
  const Material m = test::elastic_material(1e8, 0.3);
  const double r = 1e-3, spacing = 2.15e-3;  // circumradius 1.1 r: neighbours along x overlap by 0.05 r
  Grains g;
  const double dt = 0.05 * std::sqrt(m.density * r * r / m.contact.kn);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 30; ++x) {
      const int k = 30 * y + x;
      g.add(test::regular({x * spacing, y * spacing}, r * 1.1, k % 11 == 5 ? 12 : 6), m.density, 0, Motion::Free, {},
            0.0, dt);
    }
  WorldSettings ws;
  ws.dt = dt;
  return World(std::move(g), {m}, ws);
}

}  // namespace

// A square lattice of slightly overlapping grains, hexagons with a 12-gon every eleventh
// grain: a sixth or so of the pairs take the general path, and the pairs (~1330) fill
// six blocks of the contacts stage. On one thread the stage fills every pass of the
// lanes but the step's last: the chunks count the pairs for the lanes and run across the
// blocks. (Chunks of a fixed number of pairs left ~5 % of the lanes empty at 400 grains,
// 0.3 % now: docs/performance.md, "Full lanes".)
TEST(OverlapLanes, OneThreadLeavesLanesEmptyOnlyInTheStepsLastPass) {
  if (!detail::overlap_batch_lanes()) GTEST_SKIP() << "no AVX-512 lanes: the batch is the pair-by-pair loop";
  test::ThreadCount team(1);
  World w = lattice();
  const int steps = 4;
  const OverlapLaneCounts before = w.profile.lanes;  // the constructor's forces
  std::uint64_t evaluated = 0;
  for (int k = 0; k < steps; ++k) {
    const std::uint64_t left_before = w.profile.pairs_left_apart;
    const std::size_t pairs = w.pairs.size();
    w.step();
    evaluated += pairs - (w.profile.pairs_left_apart - left_before);
  }
  const std::uint64_t passes = w.profile.lanes.passes - before.passes, in_lanes = w.profile.lanes.pairs - before.pairs;
  ASSERT_GT(w.pairs.size(), 4u * 256u) << "pairs over several blocks";
  // The general path's pairs are not in the lanes.
  EXPECT_LT(in_lanes, evaluated * 19 / 20);
  EXPECT_GT(in_lanes, evaluated / 2);
  // At most the last pass of each step has empty lanes.
  EXPECT_LE(8 * passes - in_lanes, 7u * steps);
  EXPECT_GE(8 * passes, in_lanes);
}

// The stage's energy books are sums over its blocks of pairs, each formed in key order
// (across the blocks of a chunk on one thread): whatever the chunks, the stored elastic
// energy is the sum of the contacts' own, 1/2 k_n dx_n^2 + 1/2 k_t dx_t^2 (the law's),
// to round-off. A block's sums run on into the next, or lost, would miss by whole blocks.
TEST(ContactsStage, TheEnergyBooksAreTheSumsOfTheContacts) {
  test::ThreadCount team(1);
  World w = lattice();
  w.run(3);
  w.record_contacts = true;
  w.step();
  ASSERT_GT(w.pairs.size(), 4u * 256u) << "pairs over several blocks";
  ASSERT_GT(w.records.size(), 4u * 256u / 2);
  const ContactParams& p = w.materials()[0].contact;
  long double en = 0.0L, et = 0.0L;
  for (const ContactRecord& r : w.records) {
    en += 0.5L * p.kn * r.overlap.depth * r.overlap.depth;
    et += 0.5L * static_cast<long double>(r.result.ft) * r.result.ft / p.kt;
  }
  EXPECT_GT(en, 0.0L);
  EXPECT_NEAR(w.energies.elastic_normal / static_cast<double>(en), 1.0, 1e-12);
  EXPECT_GT(et, 0.0L);
  EXPECT_NEAR(w.energies.elastic_tangential / static_cast<double>(et), 1.0, 1e-12);
}
