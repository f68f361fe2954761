// Determinism by construction (practices.md): the same input and seed give a
// bit-identical state hash and energy books, whatever the thread count.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>

#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

#include "polydem/block_ops.hpp"
#include "polydem/law_lanes.hpp"
#include "polydem/overlap.hpp"
#include "polydem/state_hash.hpp"
#include "polydem/voronoi.hpp"
#include "polydem/world.hpp"
#include "test_support.hpp"

using namespace polydem;

namespace {

// A Voronoi sample with voids falling under gravity into a fixed three-walled box:
// contacts are born, slide and die, and the pair list is rebuilt many times.
// The law's eight-lane passes of the run go to *law_passes where asked.
std::uint64_t settle_hash(int threads, std::uint64_t seed, int steps, std::uint64_t* law_passes = nullptr) {
  test::ThreadCount team(threads);
  VoronoiOptions o;
  o.nx = 12;
  o.ny = 12;
  o.width = o.height = 0.012;
  o.seed = seed;
  o.shrink = 0.9;
  const Sample s = generate_voronoi(o);
  double ts = 0.0;
  const Material m = test::damped_material(1e8, 0.3, ts);
  const double dt = 0.05 * ts;
  Grains g;
  for (const auto& poly : s.grains) g.add(poly, m.density, 0, Motion::Free, {}, 0.0, dt);
  g.add(test::box({0.006, -0.001}, 0.016, 0.002), m.density, 0, Motion::Fixed, {}, 0.0, dt);
  g.add(test::box({-0.001, 0.006}, 0.002, 0.016), m.density, 0, Motion::Fixed, {}, 0.0, dt);
  g.add(test::box({0.013, 0.006}, 0.002, 0.016), m.density, 0, Motion::Fixed, {}, 0.0, dt);
  WorldSettings ws;
  ws.dt = dt;
  ws.gravity = {0.0, -2000.0};  // strong gravity: a lot happens in few steps
  ws.parallel_min_grains = 0;   // open every OpenMP region, even for this small sample
  World w(std::move(g), {m}, ws);
  w.run(static_cast<std::uint64_t>(steps));
  if (law_passes) *law_passes = w.profile.law_passes;
  EXPECT_GT(w.pairs.active_count(), 50u);
  // Pairs over more than one of the contacts stage's blocks (256 pairs), whose sums the
  // threads form apart and one thread across them in a run (World::contacts_stage).
  EXPECT_GT(w.pairs.size(), 256u);
  EXPECT_GT(w.broadphase.rebuild_count(), 2u);
  EXPECT_GT(w.energies.work_external, 0.0);  // gravity has done work on the falling grains
  // The books close (Energies::balance) to the integrator's drift through the impacts at
  // this time step, ~1 % of the work put in here; an external book lost or misread on the
  // threads (the scene opens every region, on one thread too) misses by the whole work.
  EXPECT_LT(std::fabs(w.energies.balance()), 0.03 * w.energies.work_external);
  // The step sums the kinetic energies in the work books' pass; refresh_energies sums them
  // on their own: the same blocks and additions, so the same bits.
  const Energies stepped = w.energies;
  w.refresh_energies();
  EXPECT_EQ(std::bit_cast<std::uint64_t>(stepped.kinetic_translational),
            std::bit_cast<std::uint64_t>(w.energies.kinetic_translational));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(stepped.kinetic_rotational),
            std::bit_cast<std::uint64_t>(w.energies.kinetic_rotational));
  // The state and every energy book (the work of gravity goes through the external books
  // opened in the accumulate pass and closed in the corrector's).
  std::uint64_t h = state_hash(w);
  for (double e :
       {stepped.kinetic_translational, stepped.kinetic_rotational, stepped.elastic_normal, stepped.elastic_tangential,
        stepped.dissipated_damping, stepped.dissipated_friction, stepped.work_external})
    h = (h ^ std::bit_cast<std::uint64_t>(e)) * 0x100000001b3ull;
  return h;
}

}  // namespace

TEST(Determinism, SameSeedSameHashForOneAndTwoThreads) {
  const std::uint64_t h1 = settle_hash(1, 7, 3000);
  const std::uint64_t h1again = settle_hash(1, 7, 3000);
  EXPECT_EQ(h1, h1again);
  // (Without OpenMP "two threads" would be one: nothing to compare.)
  if (test::kHaveThreads) {
    EXPECT_EQ(h1, settle_hash(2, 7, 3000));
  }
  EXPECT_NE(h1, settle_hash(1, 8, 3000)) << "a different seed must give a different state";
}

namespace {
// A kernel's testing hook `allow`, turned on again however the test ends.
struct LanesAllowed {
  void (*allow)(bool);
  ~LanesAllowed() { allow(true); }
};

// The settling run with a kernel's vector lanes and with its scalar code (switched by its
// testing hook `allow`): the same bits. `lanes_run` says whether the lanes run on this CPU.
void expect_lanes_give_the_same_run(bool lanes_run, void (*allow)(bool), const char* name) {
  if (!lanes_run) {
    ::testing::Test::RecordProperty(name, "not on this CPU: not checked");
    GTEST_SKIP() << "no AVX-512F: " << name << " take their scalar code here";
  }
  const LanesAllowed restore{allow};
  const std::uint64_t h = settle_hash(1, 7, 3000);
  allow(false);
  const std::uint64_t scalar = settle_hash(1, 7, 3000);
  allow(true);
  EXPECT_EQ(scalar, h) << name;
}
}  // namespace

TEST(Determinism, BlockDivisionsInLanesGiveTheSameRun) {
  // The predictor's and the corrector's divisions and roots, taken for blocks of grains
  // in vector lanes (block_ops.hpp), against their scalar loops: the same run, bit for
  // bit (147 grains: blocks of 64, 64 and a tail of 19).
  expect_lanes_give_the_same_run(detail::block_ops_lanes(), detail::set_block_ops_lanes, "block_ops_lanes");
}

TEST(Determinism, LawInLanesGivesTheSameRun) {
  // The paper's law for eight contacts per vector pass (law_lanes.hpp) against the scalar
  // law of the contacts loop: the same run, bit for bit (forces, torques, springs, slip
  // states and the energy books all enter the hash or the next steps).
  expect_lanes_give_the_same_run(law_lanes::available(), detail::set_law_lanes, "law_lanes");
  // ... and the lanes were taken, where they are allowed only.
  if (!law_lanes::available()) return;
  const LanesAllowed restore{detail::set_law_lanes};
  std::uint64_t on = 0, off = 0;
  settle_hash(1, 7, 3000, &on);
  detail::set_law_lanes(false);
  settle_hash(1, 7, 3000, &off);
  EXPECT_GT(on, 200u);
  EXPECT_EQ(off, 0u);
}

TEST(Determinism, EveryOverlapSimdLevelGivesTheSameRun) {
  // The overlap kernel's lanes (AVX-512) and its scalar path at every lower SIMD level
  // follow one rule book, the walk from the last step's crossings included (its hints
  // carry over from step to step): the same run, bit for bit, whichever the CPU has.
  // (Where the walk's rule differs from the search alone, an exact zero far from the
  // overlap, is rare in such a run; OverlapWalk.ACertifiedHint... covers that case.)
  const int best = detail::overlap_simd_level();
  const std::uint64_t h = settle_hash(1, 7, 3000);
  for (int level = 0; level < best; ++level) {
    detail::set_overlap_simd_limit(level);
    EXPECT_EQ(settle_hash(1, 7, 3000), h) << "SIMD level " << level << " against " << best;
  }
  detail::set_overlap_simd_limit(-1);
}
