// The damping stage (damping.hpp): Eq. (5) integrated by backward Euler per contact.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>

#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

#include "polydem/damping.hpp"
#include "polydem/fetch_ahead.hpp"
#include "polydem/polygon.hpp"
#include "polydem/state_hash.hpp"
#include "polydem/tail_stealing.hpp"
#include "polydem/voronoi.hpp"
#include "polydem/world.hpp"
#include "test_support.hpp"

using namespace polydem;

namespace {

// Two overlapping squares of equal size moving apart along x at +-u0/2 with a soft
// spring: the contact point lies on the line of centres, so no torque arm, and the
// relative velocity obeys u' = -gamma_n u - (k_n/m_eff) x (Eq. 5 with m = m_eff).
struct Pair {
  World w;
  double m, gamma;
};

Pair make_pair(double gamma_ts, double dt_ts, double kn = 1e2) {
  Material mat = test::elastic_material(kn, 0.0);
  const double a = 1e-3;
  const double m = mat.density * a * a;
  const double ts = std::sqrt(m / 1e8);  // time scale of a stiff contact, fixed
  mat.contact.gamma_n = gamma_ts / ts;
  mat.contact.gamma_t = 0.0;
  const double dt = dt_ts * ts;
  Grains g;
  const double u0 = 1e-3;
  g.add(test::box({-0.45 * a, 0.0}, a, a), mat.density, 0, Motion::Free, {-0.5 * u0, 0.0}, 0.0, dt);
  g.add(test::box({+0.45 * a, 0.0}, a, 1.2 * a), mat.density, 0, Motion::Free, {0.5 * u0, 0.0}, 0.0, dt);
  WorldSettings s;
  s.dt = dt;
  return {World(std::move(g), {mat}, s), m, mat.contact.gamma_n};
}

// Turns the eight-lane sweep back on however a test that switched it ends.
struct LanesRestored {
  ~LanesRestored() { detail::set_damping_lanes(true); }
};

double relative_speed(const World& w) { return w.grains.velocity(0, w.dt()).x - w.grains.velocity(1, w.dt()).x; }

}  // namespace

TEST(Damping, RelativeVelocityDecaysAtGammaN) {
  // gamma_n dt = 0.01: the decay over 50 steps must match exp(-gamma t) to O(gamma dt).
  Pair p = make_pair(10.0, 0.001);
  const double u0 = relative_speed(p.w);
  for (int k = 0; k < 50; ++k) p.w.step();
  ASSERT_EQ(p.w.pairs.active_count(), 1u);
  const double expect = u0 * std::exp(-p.gamma * p.w.time);
  EXPECT_NEAR(relative_speed(p.w), expect, 0.02 * std::fabs(u0));
  // Momentum is untouched by the damping impulses.
  const double ptot = p.w.grains.mass[0] * p.w.grains.velocity(0, p.w.dt()).x +
                      p.w.grains.mass[1] * p.w.grains.velocity(1, p.w.dt()).x;
  EXPECT_NEAR(ptot, p.w.grains.mass[0] * (-0.5e-3) + p.w.grains.mass[1] * 0.5e-3, 1e-15);
}

TEST(Damping, StableForAnyTimeStepAndDissipationMatchesEnergyLost) {
  // gamma dt = 5: far beyond what an explicit viscous force survives. The relative
  // velocity must decrease monotonically and the books must close.
  Pair p = make_pair(10.0, 0.5);
  double prev = std::fabs(relative_speed(p.w));
  const double e0 = p.w.energies.kinetic() + p.w.energies.elastic();
  ASSERT_GT(p.w.energies.elastic(), 0.0);
  for (int k = 0; k < 5; ++k) {
    p.w.step();
    const double u = std::fabs(relative_speed(p.w));
    EXPECT_LT(u, prev);
    prev = u;
  }
  const Energies& e = p.w.energies;
  EXPECT_NEAR(e.kinetic() + e.elastic() + e.dissipated_damping, e0, 1e-6 * e0);
}

TEST(Damping, ImpulseConvergesToEquationFiveForce) {
  // The mean viscous force of the step (J / dt) approaches -m_eff gamma_n u as gamma dt -> 0.
  for (double dt_ts : {0.01, 0.001, 0.0001}) {
    Pair p = make_pair(1.0, dt_ts);
    const double u = relative_speed(p.w);
    p.w.step();
    const double m_eff = 1.0 / (1.0 / p.w.grains.mass[0] + 1.0 / p.w.grains.mass[1]);
    const double expect = -m_eff * p.gamma * u;
    const double got = p.w.pairs.history[0].fn_visc;
    // Normal from j (right) to i (left) is -x; u is along x: the force along n is +m gamma u.
    EXPECT_NEAR(-got, expect, 2.0 * p.gamma * p.w.dt() * std::fabs(expect)) << dt_ts;
  }
}

namespace {

// A dense Voronoi packing (exact tessellation enlarged by 1.0005, as in the whole-step
// benchmark) with random grain velocities, a few fixed grains on the left edge, and
// every OpenMP region open (parallel_min_grains = 0). 40 x 40 grains give ~5000
// candidates, several sweep blocks per colour, so two threads really share the colours.
World dense_world(bool mixed = false, std::vector<Material>* materials = nullptr) {
  VoronoiOptions o;
  o.nx = o.ny = 40;
  o.width = o.height = 0.04;
  o.seed = 3;
  o.shrink = 1.0;
  std::vector<std::vector<Vec2>> polys = generate_voronoi(o).grains;
  for (auto& p : polys) {
    const Vec2 c = polygon_centroid(p);
    for (Vec2& v : p) v = c + (v - c) * 1.0005;
  }
  Material m = test::elastic_material(1e8, 0.3);
  const double ts = std::sqrt(m.density * 1e-6 / m.contact.kn);
  m.contact.gamma_n = 10.0 / ts;
  m.contact.gamma_t = 0.33 * m.contact.gamma_n;
  const double dt = 0.03 * ts;
  // With `mixed`, a second material without normal damping on every third grain (pairs
  // of it mix to half the normal rate; pairs of two of them have none).
  Material m2 = m;
  m2.name = "undamped-normal";
  m2.contact.gamma_n = 0.0;
  test::SplitMix rng(11);
  Grains g;
  int k = 0;
  for (const auto& p : polys) {
    const Vec2 c = polygon_centroid(p);
    const Motion mo = c.x < 0.002 ? Motion::Fixed : Motion::Free;
    const Vec2 v{rng.uniform(-1e-3, 1e-3), rng.uniform(-1e-3, 1e-3)};
    const std::uint16_t mat = (mixed && ++k % 3 == 0) ? 1 : 0;
    g.add(p, m.density, mat, mo, mo == Motion::Free ? v : Vec2{}, mo == Motion::Free ? rng.uniform(-1.0, 1.0) : 0.0,
          dt);
  }
  WorldSettings ws;
  ws.dt = dt;
  ws.parallel_min_grains = 0;
  std::vector<Material> mats = mixed ? std::vector<Material>{m, m2} : std::vector<Material>{m};
  if (materials) *materials = mats;
  return World(std::move(g), mats, ws);
}

// A hash of every pair's viscous forces, bit for bit.
std::uint64_t viscous_hash(const World& w) {
  std::uint64_t visc = 0;
  for (const ContactHistory& h : w.pairs.history)
    visc = visc * 1000003u ^ std::bit_cast<std::uint64_t>(h.fn_visc) ^ (std::bit_cast<std::uint64_t>(h.ft_visc) << 1);
  return visc;
}

}  // namespace

namespace {

// Sets the region size of the damping sweep's schedules for a scope (0: the default).
struct RegionGrains {
  explicit RegionGrains(std::size_t n) { detail::set_damping_region_grains(n); }
  ~RegionGrains() { detail::set_damping_region_grains(0); }
  RegionGrains(const RegionGrains&) = delete;
  RegionGrains& operator=(const RegionGrains&) = delete;
};

// The colour order of damping.hpp, computed here from its definition: a greedy colouring
// in key order (the lowest colour not yet used at a free grain of the pair; from 63 on,
// the remainder), then colour by colour, ascending pair index within each.
struct ColourOrder {
  std::vector<unsigned> colour;
  std::vector<std::uint32_t> order;
};
ColourOrder colour_order(const PairList& pairs, const Grains& g) {
  const std::size_t np = pairs.size();
  ColourOrder co;
  co.colour.resize(np);
  std::vector<std::vector<bool>> used(g.size(), std::vector<bool>(64, false));
  for (std::size_t p = 0; p < np; ++p) {
    const std::uint32_t i = PairList::first(pairs.key(p)), j = PairList::second(pairs.key(p));
    const bool fi = g.motion[i] == Motion::Free, fj = g.motion[j] == Motion::Free;
    unsigned c = 0;
    while (c < 63 && ((fi && used[i][c]) || (fj && used[j][c]))) ++c;
    if (c < 63) {
      if (fi) used[i][c] = true;
      if (fj) used[j][c] = true;
    }
    co.colour[p] = c;
  }
  co.order.resize(np);
  for (std::size_t p = 0; p < np; ++p) co.order[p] = static_cast<std::uint32_t>(p);
  std::stable_sort(co.order.begin(), co.order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return co.colour[a] < co.colour[b]; });
  return co;
}

// Per free grain, its pairs in the order given.
std::vector<std::vector<std::uint32_t>> sequences(const std::vector<std::uint32_t>& order, const PairList& pairs,
                                                  const Grains& g) {
  std::vector<std::vector<std::uint32_t>> seq(g.size());
  for (std::uint32_t p : order)
    for (std::uint32_t k : {PairList::first(pairs.key(p)), PairList::second(pairs.key(p))})
      if (g.motion[k] == Motion::Free) seq[k].push_back(p);
  return seq;
}

}  // namespace

// The sweep's order (damping.hpp, "Regions") must be a valid reordering of the colour
// order: every pair once; blocks of one colour whose pairs share no free grain (they run
// on vector lanes); units of one stage that share no free grain (they run on the threads
// in any order); and at every free grain the sequence of its pairs of the colour order,
// which makes the sweep's result that of the colour order. Regions of 64 and 160 grains
// in a 40 x 40 packing put pairs in every stage, the late one included.
namespace {

// Checks the sweep order of a schedule of `pairs` with regions of `region` grains against
// the colour order (see the test below); returns the number of pairs per stage.
std::vector<std::size_t> check_sweep_order(const PairList& pairs, const Grains& g, std::size_t region) {
  const std::size_t np = pairs.size();
  const ColourOrder co = colour_order(pairs, g);
  const auto expected = sequences(co.order, pairs, g);
  const auto free_grains = [&](std::uint32_t p) {
    std::vector<std::uint32_t> out;
    for (std::uint32_t k : {PairList::first(pairs.key(p)), PairList::second(pairs.key(p))})
      if (g.motion[k] == Motion::Free) out.push_back(k);
    return out;
  };
  RegionGrains guard(region);
  ContactSchedule sc;
  sc.update(pairs, g);
  std::vector<std::size_t> stage_pairs;
  EXPECT_EQ(sc.order.size(), np);
  if (sc.order.size() != np) return stage_pairs;
  std::vector<int> seen(np, 0);
  for (std::uint32_t p : sc.order) ++seen[p];
  for (int v : seen) EXPECT_EQ(v, 1);

  // Blocks tile the order; each is one colour, ascending, and shares no free grain
  // unless it is the remainder's.
  const std::size_t nb = sc.block_start.size();
  EXPECT_EQ(sc.block_end.size(), nb);
  EXPECT_EQ(sc.block_colour.size(), nb);
  std::uint32_t at = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    EXPECT_EQ(sc.block_start[b], at);
    EXPECT_GT(sc.block_end[b], sc.block_start[b]);
    EXPECT_LE(sc.block_end[b] - sc.block_start[b], ContactSchedule::kBlock);
    std::vector<std::uint32_t> owner;
    for (std::uint32_t s = sc.block_start[b]; s < sc.block_end[b]; ++s) {
      const std::uint32_t p = sc.order[s];
      const unsigned c = co.colour[p];
      EXPECT_EQ(c == 63 ? ContactSchedule::kMaxColours : c, sc.block_colour[b]);
      if (s > sc.block_start[b]) {
        EXPECT_LT(sc.order[s - 1], p);
      }
      if (c == 63) continue;
      for (std::uint32_t k : free_grains(p)) {
        EXPECT_EQ(std::count(owner.begin(), owner.end(), k), 0) << "block " << b;
        owner.push_back(k);
      }
    }
    at = sc.block_end[b];
  }
  EXPECT_EQ(at, np);

  // Units tile the blocks, stages the units; the units of a stage share no free grain.
  EXPECT_EQ(sc.unit_block.front(), 0u);
  EXPECT_EQ(sc.unit_block.back(), nb);
  EXPECT_TRUE(std::is_sorted(sc.unit_block.begin(), sc.unit_block.end()));
  EXPECT_EQ(sc.stage_unit.front(), 0u);
  EXPECT_EQ(sc.stage_unit.back(), sc.unit_block.size() - 1);
  EXPECT_TRUE(std::is_sorted(sc.stage_unit.begin(), sc.stage_unit.end()));
  // Three region stages, a late stage per colour and the late remainder's.
  EXPECT_EQ(sc.stage_unit.size(), ContactSchedule::kLateStage + sc.colours() + 2);
  for (std::size_t st = 0; st + 1 < sc.stage_unit.size(); ++st) {
    std::vector<std::uint32_t> unit_of(g.size(), std::uint32_t(-1));
    std::size_t count = 0;
    for (std::uint32_t u = sc.stage_unit[st]; u < sc.stage_unit[st + 1]; ++u)
      for (std::uint32_t b = sc.unit_block[u]; b < sc.unit_block[u + 1]; ++b)
        for (std::uint32_t s = sc.block_start[b]; s < sc.block_end[b]; ++s, ++count)
          for (std::uint32_t k : free_grains(sc.order[s])) {
            EXPECT_TRUE(unit_of[k] == std::uint32_t(-1) || unit_of[k] == u) << "stage " << st << " grain " << k;
            unit_of[k] = u;
          }
    stage_pairs.push_back(count);
  }
  std::size_t late = 0;
  for (std::size_t st = ContactSchedule::kLateStage; st < stage_pairs.size(); ++st) late += stage_pairs[st];
  EXPECT_EQ(late, sc.late_pairs());

  // At every free grain, the colour order's sequence.
  const auto got = sequences(sc.order, pairs, g);
  for (std::size_t k = 0; k < g.size(); ++k) EXPECT_EQ(got[k], expected[k]) << "grain " << k;
  if (region == std::size_t(1) << 30) {
    EXPECT_EQ(sc.order, co.order) << "one region: the colour order itself";
  }
  return stage_pairs;
}

}  // namespace

// The sweep's order (damping.hpp, "Regions") must be a valid reordering of the colour
// order: every pair once; blocks of one colour whose pairs share no free grain (they run
// on vector lanes); units of one stage that share no free grain (they run on the threads
// in any order); and at every free grain the sequence of its pairs of the colour order,
// which makes the sweep's result that of the colour order. Regions of 64 and 160 grains
// in a 40 x 40 packing put pairs in every region stage and late ones; a star of 70 pairs
// at one grain gives it the remainder (colour 63) too, in region units and late.
TEST(Damping, SweepOrderKeepsEachGrainsSequenceOfTheColourOrder) {
  World w = dense_world();
  for (std::size_t region : {std::size_t(1) << 30, std::size_t(0), std::size_t(64), std::size_t(160)}) {
    SCOPED_TRACE("region grains " + std::to_string(region));
    const std::vector<std::size_t> stage_pairs = check_sweep_order(w.pairs, w.grains, region);
    ASSERT_GE(stage_pairs.size(), ContactSchedule::kLateStage + 1);
    if (region == 64 || region == 160) {
      for (unsigned st = 0; st < ContactSchedule::kLateStage; ++st) EXPECT_GT(stage_pairs[st], 0u) << "stage " << st;
      std::size_t late = 0;
      for (std::size_t st = ContactSchedule::kLateStage; st < stage_pairs.size(); ++st) late += stage_pairs[st];
      EXPECT_GT(late, 0u);
    }
  }
  // The star: a free grain c and the next 70 grains (some fixed), and a few pairs
  // among those grains, so that remainder pairs share grains with coloured ones.
  std::uint32_t c = 0;
  while (w.grains.motion[c] != Motion::Free) ++c;
  std::vector<std::uint64_t> keys;
  for (std::uint32_t k = c + 1; k <= c + 70; ++k) keys.push_back(pair_key(c, k));
  for (std::uint32_t k = c + 1; k + 1 <= c + 70; k += 7) keys.push_back(pair_key(k, k + 1));
  std::sort(keys.begin(), keys.end());
  PairList star;
  star.replace(keys);
  for (std::size_t region : {std::size_t(0), std::size_t(16), std::size_t(64)}) {
    SCOPED_TRACE("star, region grains " + std::to_string(region));
    check_sweep_order(star, w.grains, region);
    RegionGrains guard(region);
    ContactSchedule sc;
    sc.update(star, w.grains);
    EXPECT_EQ(sc.colours(), 63u);
    EXPECT_GT(std::count(sc.block_colour.begin(), sc.block_colour.end(), ContactSchedule::kMaxColours), 0);
  }
}

// The force order (ContactSchedule): at each grain, the pairs of its home segment, then
// its late pairs, must be all its pairs in key order, each once, the home ones a prefix.
// Against lists made here from the keys: per grain, its pairs in ascending index. The
// default segments (256 pairs here) give most grains of the 40 x 40 packing late pairs;
// 1 << 20, none.
TEST(Damping, ForceOrderIsEachGrainsKeyOrder) {
  World w = dense_world();
  const PairList& pairs = w.pairs;
  const std::size_t n = w.grains.size(), np = pairs.size();
  std::vector<std::vector<std::uint32_t>> expected(n);  // pair | kSecond, ascending
  for (std::size_t p = 0; p < np; ++p) {
    expected[PairList::first(pairs.key(p))].push_back(static_cast<std::uint32_t>(p));
    expected[PairList::second(pairs.key(p))].push_back(static_cast<std::uint32_t>(p) | ContactSchedule::kSecond);
  }
  for (std::size_t seg : {std::size_t(512), std::size_t(0), std::size_t(1) << 20}) {
    SCOPED_TRACE("segment pairs " + std::to_string(seg));
    test::SegmentPairs guard(seg);
    ContactSchedule sc;
    sc.update(pairs, w.grains);
    const std::size_t s = sc.segment_pairs();
    ASSERT_EQ(sc.first_pair.size(), n);
    ASSERT_EQ(sc.force_late_start.size(), n + 1);
    std::size_t with_late = 0;
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<std::uint32_t> got;
      EXPECT_EQ(sc.first_pair[i] == ContactSchedule::kNoPair, expected[i].empty()) << i;
      if (sc.first_pair[i] != ContactSchedule::kNoPair) {
        // The home segment's pairs of grain i, in pair order.
        const std::size_t lo = sc.first_pair[i] / s * s, hi = std::min(np, lo + s);
        for (std::size_t p = lo; p < hi; ++p) {
          if (PairList::first(pairs.key(p)) == i) got.push_back(static_cast<std::uint32_t>(p));
          if (PairList::second(pairs.key(p)) == i)
            got.push_back(static_cast<std::uint32_t>(p) | ContactSchedule::kSecond);
        }
        ASSERT_FALSE(got.empty()) << i;
        EXPECT_EQ(got.front() & ~ContactSchedule::kSecond, sc.first_pair[i]) << i;
      }
      got.insert(got.end(), sc.force_late.begin() + sc.force_late_start[i],
                 sc.force_late.begin() + sc.force_late_start[i + 1]);
      with_late += sc.force_late_start[i + 1] > sc.force_late_start[i];
      ASSERT_EQ(got, expected[i]) << "grain " << i;
    }
    if (seg == 0) {  // a 32nd of the ~5600 pairs, rounded up to 256
      EXPECT_EQ(s, 256u);
      EXPECT_GT(with_late, n / 2);
    }
    if (seg == std::size_t(1) << 20) {
      EXPECT_EQ(with_late, 0u);
    }
  }
}

// The bits of the sweep in regions against those of the colour order (one region over
// every grain), on one and two threads: the same velocities and viscous forces, bit for
// bit. The energy removed is summed in other blocks: the same positive terms, grouped
// otherwise, so it may differ by round-off alone (~1e-16 per term of ~5000).
TEST(Damping, RegionsGiveTheBitsOfTheColourOrder) {
  World w = dense_world(true);
  w.run(10);
  const PairTable table(w.materials());
  const auto sweep = [&](std::size_t region, int threads, Grains& g, PairList& pl) {
    RegionGrains guard(region);
    test::ThreadCount team(threads);
    ContactSchedule sc;
    const double removed = damp_contacts(g, pl, table, w.settings().dt, sc, threads > 1);
    if (region == std::size_t(1) << 30) {
      EXPECT_EQ(sc.order, colour_order(w.pairs, w.grains).order);
    }
    return removed;
  };
  Grains g0 = w.grains;
  PairList p0 = w.pairs;
  const double r0 = sweep(std::size_t(1) << 30, 1, g0, p0);
  ASSERT_GT(r0, 0.0);
  for (std::size_t region : {std::size_t(64), std::size_t(160)})
    for (int threads : {1, 2}) {
      if (threads > 1 && !test::kHaveThreads) continue;  // it would be the one-thread case again
      SCOPED_TRACE("region grains " + std::to_string(region) + ", threads " + std::to_string(threads));
      Grains g1 = w.grains;
      PairList p1 = w.pairs;
      const double r1 = sweep(region, threads, g1, p1);
      EXPECT_NEAR(r1 / r0, 1.0, 1e-12);
      for (std::size_t i = 0; i < g0.size(); ++i) {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(g0.lin[i][1].x), std::bit_cast<std::uint64_t>(g1.lin[i][1].x)) << i;
        ASSERT_EQ(std::bit_cast<std::uint64_t>(g0.lin[i][1].y), std::bit_cast<std::uint64_t>(g1.lin[i][1].y)) << i;
        ASSERT_EQ(std::bit_cast<std::uint64_t>(g0.ang[i][1]), std::bit_cast<std::uint64_t>(g1.ang[i][1])) << i;
      }
      for (std::size_t p = 0; p < p0.size(); ++p) {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(p0.history[p].fn_visc),
                  std::bit_cast<std::uint64_t>(p1.history[p].fn_visc));
        ASSERT_EQ(std::bit_cast<std::uint64_t>(p0.history[p].ft_visc),
                  std::bit_cast<std::uint64_t>(p1.history[p].ft_visc));
      }
    }
}

namespace {

void expect_same_orders(const ContactSchedule& a, const ContactSchedule& b, const char* what) {
  EXPECT_EQ(a.order, b.order) << what;
  EXPECT_EQ(a.block_start, b.block_start) << what;
  EXPECT_EQ(a.block_end, b.block_end) << what;
  EXPECT_EQ(a.block_colour, b.block_colour) << what;
  EXPECT_EQ(a.unit_block, b.unit_block) << what;
  EXPECT_EQ(a.stage_unit, b.stage_unit) << what;
  EXPECT_EQ(a.first_pair, b.first_pair) << what;
  EXPECT_EQ(a.force_late, b.force_late) << what;
  EXPECT_EQ(a.force_late_start, b.force_late_start) << what;
}

}  // namespace

// The schedule keeps no copy of the keys; it recognises them by the list's revision.
// Every way a key list can change must still rebuild it: a rebuild (replace), a loaded
// checkpoint (restore), a different list of the same size made separately (its revision
// must differ although both lists were changed once), a change of motion. A schedule
// that missed one would keep the orders of the old keys, which this compares against a
// fresh schedule of the new ones.
TEST(Damping, ScheduleFollowsEveryChangeOfTheKeys) {
  World w = dense_world();
  const std::vector<std::uint64_t> keys = w.pairs.keys();
  ASSERT_GT(keys.size(), 10u);
  // Same size, other keys: drop the first pair, add one that is not a candidate.
  std::vector<std::uint64_t> other(keys.begin() + 1, keys.end());
  const std::uint32_t n = static_cast<std::uint32_t>(w.grains.size());
  for (std::uint32_t j = n - 1; j > 0; --j)
    if (!std::binary_search(keys.begin(), keys.end(), pair_key(0, j))) {
      other.push_back(pair_key(0, j));
      break;
    }
  ASSERT_EQ(other.size(), keys.size()) << "grain 0 is a candidate of every grain";
  std::sort(other.begin(), other.end());

  PairList a, b;
  a.replace(keys);
  b.replace(other);
  EXPECT_NE(a.revision(), b.revision());
  ContactSchedule sc, fresh_a, fresh_b;
  fresh_a.update(a, w.grains);
  fresh_b.update(b, w.grains);
  ASSERT_NE(fresh_a.first_pair, fresh_b.first_pair);  // else a stale schedule would pass
  sc.update(a, w.grains);
  sc.update(b, w.grains);
  expect_same_orders(sc, fresh_b, "separately made list of the same size");

  PairList c = b;  // a copy names the same keys: nothing to rebuild, nothing stale
  EXPECT_EQ(c.revision(), b.revision());
  sc.update(c, w.grains);
  expect_same_orders(sc, fresh_b, "copy");

  c.restore(keys, std::vector<ContactHistory>(keys.size()), std::vector<std::uint8_t>(keys.size(), 0));
  sc.update(c, w.grains);
  expect_same_orders(sc, fresh_a, "restored list");

  c.replace(other);
  sc.update(c, w.grains);
  expect_same_orders(sc, fresh_b, "replaced list");

  // A moved-from list keeps its revision but not its keys.
  {
    PairList d = c;
    ContactSchedule sd;
    sd.update(d, w.grains);
    const PairList e = std::move(d);
    EXPECT_EQ(e.keys(), other);
    sd.update(d, w.grains);
    ContactSchedule fresh_d;
    fresh_d.update(d, w.grains);
    expect_same_orders(sd, fresh_d, "moved-from list");
  }

  // A grain that stops being free frees its pairs' colours.
  Grains g = w.grains;
  const std::uint32_t busy = PairList::first(other[other.size() / 2]);
  g.motion[busy] = Motion::Fixed;
  ContactSchedule fresh_g;
  fresh_g.update(c, g);
  ASSERT_NE(fresh_g.order, fresh_b.order);
  sc.update(c, g);
  expect_same_orders(sc, fresh_g, "motion changed");

  // Another segment size of the force order (the default here: 256).
  test::SegmentPairs guard(512);
  ContactSchedule fresh_s;
  fresh_s.update(c, g);
  ASSERT_NE(fresh_s.force_late, fresh_g.force_late);
  sc.update(c, g);
  expect_same_orders(sc, fresh_s, "segment size changed");
}

TEST(Damping, OneAndTwoThreadsGiveTheSameBits) {
  // The damping sweep (its stages' units), the contact forces (home segments, then the
  // late pairs in the accumulate stage) and the energy sums run on the OpenMP threads
  // here; the state, the viscous forces and the books must not change. The default
  // regions (2048 grains) hold the whole 1600-grain packing in one unit; regions of 64
  // grains give every stage units for both threads. The default segments (a 32nd of its
  // ~5600 pairs, rounded up: 256) give most grains late pairs, one segment of 2^20 none.
  // A skin of 1e-12 m rebuilds the pair list at every step: the force order must follow.
  struct Case {
    std::size_t region, segment;
    double skin;
  };
  for (const Case c : {Case{0, 0, 0.0}, Case{64, std::size_t(1) << 20, 0.0}, Case{0, 0, 1e-12}}) {
    SCOPED_TRACE("region grains " + std::to_string(c.region) + ", segment pairs " + std::to_string(c.segment) +
                 ", skin " + std::to_string(c.skin));
    RegionGrains guard(c.region);
    test::SegmentPairs segments(c.segment);
    const auto run = [c](int threads) {
      test::ThreadCount team(threads);
      World w = dense_world();
      if (c.skin > 0.0) w.broadphase.skin = c.skin;
      const std::uint64_t rebuilds = w.broadphase.rebuild_count();
      w.run(30);
      EXPECT_GT(w.pairs.active_count(), 2000u);
      if (c.skin > 0.0) {
        EXPECT_GE(w.broadphase.rebuild_count(), rebuilds + 25);
      }
      if (c.segment == 0) {
        // Late pairs that are contacts of free grains: the accumulate stage's part counts.
        ContactSchedule sc;
        sc.update(w.pairs, w.grains);
        EXPECT_EQ(sc.segment_pairs(), 256u);
        std::size_t late = 0;
        for (std::size_t i = 0; i < w.grains.size(); ++i)
          for (std::uint32_t q = sc.force_late_start[i]; q < sc.force_late_start[i + 1]; ++q)
            late += w.grains.motion[i] == Motion::Free && w.pairs.active[sc.force_late[q] & ~ContactSchedule::kSecond];
        EXPECT_GT(late, 1000u);
      }
      EXPECT_GT(w.energies.dissipated_damping, 0.0);
      const std::uint64_t visc = viscous_hash(w);
      // The kinetic energy is a blocked sum over the grains (1600 grains: two blocks, on
      // the threads); cross-checked against a plain sum in long double, which a lost or
      // doubled grain or block would miss by far more than round-off.
      long double kt = 0.0L, kr = 0.0L;
      for (std::size_t i = 0; i < w.grains.size(); ++i) {
        if (w.grains.motion[i] != Motion::Free) continue;
        const Vec2 v = w.grains.velocity(i, w.settings().dt);
        const double om = w.grains.spin(i, w.settings().dt);
        kt += 0.5L * w.grains.mass[i] * (static_cast<long double>(v.x) * v.x + static_cast<long double>(v.y) * v.y);
        kr += 0.5L * w.grains.inertia[i] * static_cast<long double>(om) * om;
      }
      EXPECT_GT(kt, 0.0L);
      EXPECT_NEAR(w.energies.kinetic_translational / static_cast<double>(kt), 1.0, 1e-12);
      EXPECT_NEAR(w.energies.kinetic_rotational / static_cast<double>(kr), 1.0, 1e-12);
      return std::array<std::uint64_t, 5>{state_hash(w), visc,
                                          std::bit_cast<std::uint64_t>(w.energies.dissipated_damping),
                                          std::bit_cast<std::uint64_t>(w.energies.kinetic_translational),
                                          std::bit_cast<std::uint64_t>(w.energies.kinetic_rotational)};
    };
    const auto one = run(1);
    if (!test::kHaveThreads) continue;  // "two threads" would be one: only run(1)'s checks
    const auto two = run(2);
    for (std::size_t k = 0; k < one.size(); ++k) EXPECT_EQ(one[k], two[k]) << "value " << k;
  }
}

TEST(Damping, BlocksTakenOverFromASlowThreadGiveTheSameBits) {
  POLYDEM_SKIP_WITHOUT_THREADS();
#ifdef POLYDEM_HAVE_OPENMP
  // Tail stealing (tail_stealing.hpp): one thread of two is held back at the start of each
  // stealing loop (the contacts stage, every damping stage, the per-grain passes), so the
  // other takes over its blocks. Whoever runs a block, the state, the viscous forces and
  // the books must be the one-thread ones, bit for bit. Regions of 64 grains give the
  // damping stages units to take over; the contacts stage has 22 segments of 256 pairs.
  RegionGrains guard(64);
  const auto run = [](int threads) {
    test::ThreadCount team(threads);
    World w = dense_world();
    w.run(30);
    return std::array<std::uint64_t, 3>{state_hash(w), viscous_hash(w),
                                        std::bit_cast<std::uint64_t>(w.energies.dissipated_damping)};
  };
  const auto one = run(1);
  for (int slow : {0, 1}) {
    SCOPED_TRACE("slow thread " + std::to_string(slow));
    detail::tail_stealing_stolen(true);
    detail::set_tail_stealing_delay(slow, 200);
    const auto two = run(2);
    detail::set_tail_stealing_delay(-1, 0);
    // 30 steps of ~20 such loops: the fast thread must have taken blocks (the count includes
    // the empty chunks of short passes; the bits above are the real check).
    EXPECT_GT(detail::tail_stealing_stolen(), 300u);
    for (std::size_t k = 0; k < one.size(); ++k) EXPECT_EQ(one[k], two[k]) << "value " << k;
  }
#endif
}

TEST(Damping, EightLaneSweepGivesTheBitsOfTheScalarSweep) {
  // On AVX-512 the colours' contacts are swept eight per vector pass
  // (src/damping_lanes.cpp); the scalar per-contact code is the definition. One sweep of
  // each on copies of a settled dense packing must leave the same velocities, viscous
  // forces and per-block energy sums (bit for bit: the blocks are small enough for the
  // order of the additions to show), here with fixed grains shared by several contacts
  // of a pass and pairs with and without normal damping. Then whole runs must agree.
  if (!detail::damping_lanes_in_use()) {
    ::testing::Test::RecordProperty("damping_lanes", "not on this CPU: not checked");
    GTEST_SKIP() << "no AVX-512F: the eight-lane sweep does not run here";
  }
  for (bool mixed : {false, true}) {
    std::vector<Material> mats;
    World w = dense_world(mixed, &mats);
    w.run(10);
    // Pairs the sweep does not touch (not in contact) must keep what they held: NaN here.
    for (ContactHistory& h : w.pairs.history) h.fn_visc = h.ft_visc = std::numeric_limits<double>::quiet_NaN();
    const PairTable table(mats);
    const auto sweep = [&](bool lanes, Grains& g, PairList& pl, ContactSchedule& sc) {
      detail::set_damping_lanes(lanes);
      const double removed = damp_contacts(g, pl, table, w.settings().dt, sc);
      detail::set_damping_lanes(true);
      return removed;
    };
    Grains g0 = w.grains, g1 = w.grains;
    PairList p0 = w.pairs, p1 = w.pairs;
    ContactSchedule s0, s1;
    const double r0 = sweep(false, g0, p0, s0), r1 = sweep(true, g1, p1, s1);
    EXPECT_GT(r0, 0.0);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(r0), std::bit_cast<std::uint64_t>(r1)) << "mixed " << mixed;
    ASSERT_EQ(s0.block_sum.size(), s1.block_sum.size());
    ASSERT_GT(s0.block_sum.size(), 10u);
    for (std::size_t b = 0; b < s0.block_sum.size(); ++b)
      ASSERT_EQ(std::bit_cast<std::uint64_t>(s0.block_sum[b]), std::bit_cast<std::uint64_t>(s1.block_sum[b]))
          << "mixed " << mixed << " block " << b;
    for (std::size_t i = 0; i < g0.size(); ++i) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(g0.lin[i][1].x), std::bit_cast<std::uint64_t>(g1.lin[i][1].x)) << i;
      ASSERT_EQ(std::bit_cast<std::uint64_t>(g0.lin[i][1].y), std::bit_cast<std::uint64_t>(g1.lin[i][1].y)) << i;
      ASSERT_EQ(std::bit_cast<std::uint64_t>(g0.ang[i][1]), std::bit_cast<std::uint64_t>(g1.ang[i][1])) << i;
    }
    std::size_t zero_normal = 0, damped = 0;
    for (std::size_t p = 0; p < p0.size(); ++p) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(p0.history[p].fn_visc), std::bit_cast<std::uint64_t>(p1.history[p].fn_visc));
      ASSERT_EQ(std::bit_cast<std::uint64_t>(p0.history[p].ft_visc), std::bit_cast<std::uint64_t>(p1.history[p].ft_visc));
      zero_normal += (p0.active[p] && p0.history[p].fn_visc == 0.0 && p0.history[p].ft_visc != 0.0) ? 1 : 0;
      damped += (p0.active[p] && p0.history[p].fn_visc != 0.0) ? 1 : 0;
    }
    EXPECT_GT(damped, 1000u);

    if (mixed) {
      EXPECT_GT(zero_normal, 50u) << "pairs without normal damping are exercised";
    }

    const auto run = [mixed](bool lanes) {
      detail::set_damping_lanes(lanes);
      World v = dense_world(mixed);
      v.run(30);
      detail::set_damping_lanes(true);
      return std::array<std::uint64_t, 2>{state_hash(v), std::bit_cast<std::uint64_t>(v.energies.dissipated_damping)};
    };
    EXPECT_EQ(run(false), run(true)) << "mixed " << mixed;
  }
}

TEST(Damping, FetchingAheadChangesNoBit) {
  // Large samples fetch grain data ahead in the contacts stage and the damping sweep
  // (software prefetch, polydem/fetch_ahead.hpp). Forced on for this 1600-grain sample
  // and forced off, on one and two threads, with the eight-lane and the scalar sweep: the
  // same state, viscous forces and books. (Under the sanitizers, whose build checks the
  // standard containers' indices, this also checks that the look-ahead reads stay inside
  // the pair and schedule arrays.)
  struct Hooks {  // restores the defaults however the test ends
    LanesRestored lanes;
    ~Hooks() { detail::reset_fetch_ahead_min_grains(); }
  } hooks;
  const auto run = [](std::size_t min_grains, int threads, bool lanes) {
    test::ThreadCount team(threads);
    detail::set_fetch_ahead_min_grains(min_grains);
    detail::set_damping_lanes(lanes);
    World w = dense_world(true);
    w.run(20);
    return std::array<std::uint64_t, 3>{state_hash(w), viscous_hash(w),
                                        std::bit_cast<std::uint64_t>(w.energies.dissipated_damping)};
  };
  const std::size_t never = std::numeric_limits<std::size_t>::max();
  const auto ref = run(never, 1, true);
  for (int threads : {1, 2})
    for (bool lanes : {true, false}) {
      if (threads > 1 && !test::kHaveThreads) continue;  // it would be the one-thread case again
      EXPECT_EQ(run(0, threads, lanes), ref) << threads << " threads, lanes " << lanes;
      EXPECT_EQ(run(never, threads, lanes), ref) << threads << " threads, lanes " << lanes;
    }
}

TEST(Damping, ContactsBetweenImmobileGrainsAreLeftAlone) {
  // A contact between two grains that are not free (fixed or prescribed: zero inverse
  // mass) has no impulse to give: both sweeps skip it (the scalar `inv_sum == 0`, the
  // lanes' `act` mask), leaving its viscous forces as they were and both grains' Gear
  // velocities untouched, while the contacts next to it, in the same vector pass, are
  // damped. The broadphase never pairs two immobile grains, so only a hand-made list
  // reaches this. Row: fixed 0, fixed 1, free 2, free 3, prescribed 4, fixed 5, each
  // square overlapping the next.
  Material mat = test::elastic_material(1e2, 0.0);
  mat.contact.gamma_n = 50.0;
  mat.contact.gamma_t = 20.0;
  const double a = 1e-3, dt = 1e-6;
  const Motion kind[6] = {Motion::Fixed, Motion::Fixed, Motion::Free, Motion::Free, Motion::Prescribed, Motion::Fixed};
  Grains g;
  for (int k = 0; k < 6; ++k)
    g.add(test::box({0.95 * a * k, 0.0}, a, a), mat.density, 0, kind[k], {(k % 2 ? 1e-3 : -2e-3), 1e-4 * k},
          (k == 5 ? 0.0 : 0.1 * k), dt);
  for (int k : {0, 1, 5}) {  // fixed grains do not move, whatever they were given
    g.lin[static_cast<std::size_t>(k)][1] = Vec2{};
    g.ang[static_cast<std::size_t>(k)][1] = 0.0;
  }
  PairList pl;
  std::vector<std::uint64_t> keys;
  for (std::uint32_t k = 0; k + 1 < 6; ++k) keys.push_back(pair_key(k, k + 1));
  pl.replace(keys);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t p = 0; p < pl.size(); ++p) {
    pl.active[p] = PairList::kSticking;
    pl.point[p] = Vec2{0.95 * a * (static_cast<double>(p) + 0.5), 1e-4 * a};
    pl.normal[p] = Vec2{-1.0, 0.0};  // from j to i
    pl.history[p].fn_visc = pl.history[p].ft_visc = nan;  // the sweep's own mark
  }
  const PairTable table({mat});
  const LanesRestored restore;
  std::array<std::uint64_t, 2> bits[2];
  for (bool lanes : {false, true}) {
    detail::set_damping_lanes(lanes);
    if (lanes && !detail::damping_lanes_in_use()) {
      ::testing::Test::RecordProperty("damping_lanes", "not on this CPU: not checked");
      GTEST_SKIP() << "no AVX-512F: the scalar sweep was checked, the eight-lane one does not run here";
    }
    Grains h = g;
    PairList q = pl;
    ContactSchedule sc;
    const double removed = damp_contacts(h, q, table, dt, sc);
    EXPECT_TRUE(std::isfinite(removed) && removed > 0.0) << removed;
    for (std::size_t p = 0; p < q.size(); ++p) {
      const bool immobile = p == 0 || p == 4;  // (0, 1) fixed-fixed, (4, 5) prescribed-fixed
      EXPECT_EQ(std::isnan(q.history[p].fn_visc), immobile) << "pair " << p << " lanes " << lanes;
      EXPECT_EQ(std::isnan(q.history[p].ft_visc), immobile) << "pair " << p << " lanes " << lanes;
      if (!immobile) {
        EXPECT_NE(q.history[p].fn_visc, 0.0) << "pair " << p;
      }
    }
    for (int k : {0, 1, 4, 5}) {
      const std::size_t i = static_cast<std::size_t>(k);
      EXPECT_EQ(std::bit_cast<std::uint64_t>(h.lin[i][1].x), std::bit_cast<std::uint64_t>(g.lin[i][1].x)) << k;
      EXPECT_EQ(std::bit_cast<std::uint64_t>(h.lin[i][1].y), std::bit_cast<std::uint64_t>(g.lin[i][1].y)) << k;
      EXPECT_EQ(std::bit_cast<std::uint64_t>(h.ang[i][1]), std::bit_cast<std::uint64_t>(g.ang[i][1])) << k;
    }
    EXPECT_NE(h.lin[2][1].x, g.lin[2][1].x);  // the free grains are damped
    EXPECT_NE(h.lin[3][1].x, g.lin[3][1].x);
    bits[lanes] = {std::bit_cast<std::uint64_t>(removed), std::bit_cast<std::uint64_t>(h.lin[2][1].x) ^
                                                              std::bit_cast<std::uint64_t>(h.ang[3][1])};
  }
  EXPECT_EQ(bits[0], bits[1]);
}
