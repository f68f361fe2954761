// Pairs proven apart (apart_pairs.hpp): the separating-axis bound against closed-form and
// brute-force distances, the kernel's verdict on pairs the bound calls apart, and steps
// that leave such pairs out giving the bits of steps that put every pair through the
// kernel.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include "polydem/apart_pairs.hpp"
#include "polydem/overlap.hpp"
#include "polydem/polygon.hpp"
#include "polydem/separation.hpp"
#include "polydem/state_hash.hpp"
#include "polydem/voronoi.hpp"
#include "polydem/world.hpp"
#include "test_support.hpp"

using namespace polydem;

namespace {

// Distance from p to the segment [a, b].
double point_segment(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 e = b - a;
  const double t = std::clamp(dot(p - a, e) / dot(e, e), 0.0, 1.0);
  return norm(p - (a + t * e));
}

// Distance of two disjoint convex polygons: the least distance of a vertex of one to an
// edge of the other (the closest points of two disjoint convex polygons include a vertex).
double brute_distance(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  double d = INFINITY;
  for (int pass = 0; pass < 2; ++pass) {
    const auto& p = pass == 0 ? a : b;
    const auto& q = pass == 0 ? b : a;
    for (const Vec2& v : p)
      for (std::size_t k = 0; k < q.size(); ++k) d = std::min(d, point_segment(v, q[k], q[(k + 1) % q.size()]));
  }
  return d;
}

// A random convex polygon of 3..10 vertices around c (jittered angles, radii 0.8-1.2).
std::vector<Vec2> random_polygon(test::SplitMix& rng, Vec2 c) {
  const int n = 3 + static_cast<int>(rng.next() % 8);
  std::vector<double> ang(n);
  for (int k = 0; k < n; ++k) ang[k] = 2.0 * M_PI * (k + rng.uniform(-0.35, 0.35)) / n;
  std::sort(ang.begin(), ang.end());
  const double r = rng.uniform(0.8, 1.2);
  std::vector<Vec2> v;
  for (double a : ang) v.push_back(c + Vec2{r * std::cos(a), r * std::sin(a)});
  return v;  // on a circle, so convex and counter-clockwise
}

}  // namespace

TEST(SeparationLowerBound, IsTheGapOfTwoSquaresFaceToFace) {
  for (double d : {1e-9, 1e-3, 0.25, 3.0}) {
    for (double turn : {0.0, 0.5, 2.0}) {
      const Vec2 u{std::cos(turn), std::sin(turn)};
      const auto a = test::box({0.0, 0.0}, 1.0, 1.0, turn);
      const auto b = test::box((1.0 + d) * u, 1.0, 1.0, turn);
      EXPECT_NEAR(separation_lower_bound(a, b), d, 1e-15 * 4) << d << " " << turn;
      EXPECT_NEAR(separation_lower_bound(b, a), d, 1e-15 * 4) << d << " " << turn;
    }
  }
}

TEST(SeparationLowerBound, IsTheGapOfACornerFacingAnEdge) {
  // A square turned by 45 degrees with its corner d from the edge x = 0.5 of another.
  const double h = 0.5 * std::sqrt(2.0);
  for (double d : {1e-6, 0.1}) {
    const auto a = test::box({0.0, 0.0}, 1.0, 1.0);
    const auto b = test::box({0.5 + d + h, 0.3}, 1.0, 1.0, M_PI / 4);
    EXPECT_NEAR(separation_lower_bound(a, b), d, 1e-15 * 4);
  }
}

TEST(SeparationLowerBound, NeverExceedsTheDistanceAndIsPositiveExactlyForDisjointPolygons) {
  test::SplitMix rng(2026);
  int disjoint = 0, overlapping = 0;
  for (int t = 0; t < 4000; ++t) {
    const auto a = random_polygon(rng, {0.0, 0.0});
    const double dist = rng.uniform(1.2, 2.6), dir = rng.uniform(0.0, 2.0 * M_PI);
    const auto b = random_polygon(rng, dist * Vec2{std::cos(dir), std::sin(dir)});
    const double bound = separation_lower_bound(a, b);
    Overlap ov;
    if (intersect_convex(a, b, ov)) {
      ++overlapping;
      EXPECT_LE(bound, 0.0);
    } else {
      const double d = brute_distance(a, b);
      if (d < 1e-9) continue;  // touching within round-off: either verdict is fine
      ++disjoint;
      // Two disjoint convex polygons have a separating line along one of their edges.
      EXPECT_GT(bound, 0.0);
      EXPECT_LE(bound, d * (1.0 + 1e-12));
    }
  }
  EXPECT_GT(disjoint, 500);
  EXPECT_GT(overlapping, 500);
}

TEST(ApartPairs, TheKernelFindsNoOverlapWhereTheBoundIsAboveTheMargin) {
  // Pairs pushed apart along a random direction until the bound is between 1e-7 and 1e-2
  // of their size: intersect_convex and the eight-lane batch both call them apart.
  test::SplitMix rng(77);
  std::vector<std::vector<Vec2>> as, bs;
  while (as.size() < 2000) {
    const auto a = random_polygon(rng, {0.0, 0.0});
    const double dir = rng.uniform(0.0, 2.0 * M_PI);
    const Vec2 u{std::cos(dir), std::sin(dir)};
    auto b = random_polygon(rng, {0.0, 0.0});
    // Slide b out along u until it is apart, then back to a gap of about `want`.
    const double want = std::pow(10.0, rng.uniform(-7.0, -2.0));
    double lo = 0.0, hi = 4.0;
    for (int k = 0; k < 200; ++k) {
      const double mid = 0.5 * (lo + hi);
      std::vector<Vec2> m = b;
      for (Vec2& v : m) v = v + mid * u;
      (separation_lower_bound(a, m) > want ? hi : lo) = mid;
    }
    for (Vec2& v : b) v = v + hi * u;
    if (!(separation_lower_bound(a, b) > 1e-6 * 2.0)) continue;  // the margin for radii ~1
    as.push_back(a);
    bs.push_back(b);
  }
  std::vector<OverlapQuery> q;
  for (std::size_t k = 0; k < as.size(); ++k) {
    Overlap ov;
    EXPECT_FALSE(intersect_convex(as[k], bs[k], ov)) << k;
    q.push_back({as[k], bs[k]});
  }
  std::vector<Overlap> out(q.size());
  std::unique_ptr<bool[]> hit(new bool[q.size()]);
  intersect_convex_batch(q, out.data(), hit.get());
  for (std::size_t k = 0; k < q.size(); ++k) EXPECT_FALSE(hit[k]) << k;
}

namespace {

// Voronoi grains with voids falling under strong gravity into a three-walled box, onto a
// floor that moves up (prescribed): contacts open and close, grains turn, and the list is
// rebuilt many times.
struct FallResult {
  std::uint64_t hash = 0;
  std::uint64_t left_apart = 0, pair_steps = 0, rebuilds = 0;
};

FallResult fall(int threads, bool leave_out, int steps) {
  test::ThreadCount team(threads);
  detail::set_leave_out_apart_pairs(leave_out);
  VoronoiOptions o;
  o.nx = o.ny = 10;
  o.width = o.height = 0.01;
  o.seed = 11;
  o.shrink = 0.85;
  const Sample s = generate_voronoi(o);
  double ts = 0.0;
  const Material m = test::damped_material(1e8, 0.4, ts);
  const double dt = 0.05 * ts;
  Grains g;
  for (const auto& poly : s.grains) g.add(poly, m.density, 0, Motion::Free, {}, 0.0, dt);
  g.add(test::box({0.005, -0.002}, 0.014, 0.002), m.density, 0, Motion::Prescribed, {0.0, 1.0}, 0.0, dt);
  g.add(test::box({-0.001, 0.005}, 0.002, 0.014), m.density, 0, Motion::Fixed, {}, 0.0, dt);
  g.add(test::box({0.011, 0.005}, 0.002, 0.014), m.density, 0, Motion::Fixed, {}, 0.0, dt);
  WorldSettings ws;
  ws.dt = dt;
  ws.gravity = {0.0, -3000.0};
  ws.parallel_min_grains = 0;  // open every OpenMP region, even for this small sample
  World w(std::move(g), {m}, ws);
  FallResult r;
  for (int k = 0; k < steps; ++k) {
    r.pair_steps += w.pairs.size();
    w.step();
  }
  detail::set_leave_out_apart_pairs(true);
  r.hash = state_hash(w);
  for (double e : {w.energies.kinetic_translational, w.energies.kinetic_rotational, w.energies.elastic_normal,
                   w.energies.elastic_tangential, w.energies.dissipated_damping, w.energies.dissipated_friction,
                   w.energies.work_external})
    r.hash = (r.hash ^ std::bit_cast<std::uint64_t>(e)) * 0x100000001b3ull;
  r.left_apart = w.profile.pairs_left_apart;
  r.rebuilds = w.broadphase.rebuild_count();
  return r;
}

}  // namespace

TEST(ApartPairs, LeavingThemOutGivesTheBitsOfTheKernelOnEveryPair) {
  const FallResult all = fall(1, false, 2500);
  const FallResult out = fall(1, true, 2500);
  EXPECT_EQ(all.left_apart, 0u);
  EXPECT_GT(all.rebuilds, 5u);
  // The proofs are used: a tenth of the candidates' evaluations and more are left out.
  EXPECT_GT(out.left_apart, all.pair_steps / 10);
  EXPECT_EQ(out.hash, all.hash);
  // On two threads too (each block's pairs proven apart by the thread that runs it).
  if (test::kHaveThreads) {
    EXPECT_EQ(fall(2, true, 2500).hash, all.hash);
  }
}

namespace {

// Square A (fixed) at the origin, square B (free) to its right, gap `gap`, and square C
// (free) far away, alone. Each phase drives B and C at given velocities (the Gear state
// set before every step: no gravity, no damping), so that the proofs meet grains that turn
// back and rebuilds of an unchanged list.
struct Phase {
  int steps;
  double vb, vc;  // x velocities of B and C [m/s]
};
struct DriveResult {
  std::uint64_t hash = 0, left_apart = 0;
  bool touched = false;
  std::uint64_t builds_before_touch = 0;  // of the pair list, the constructor's included
};
DriveResult drive(bool leave_out, double gap, const std::vector<Phase>& phases) {
  detail::set_leave_out_apart_pairs(leave_out);
  const Material m = test::elastic_material(1e8, 0.3);
  const double dt = 0.05 * std::sqrt(m.density * 1e-6 / m.contact.kn);
  Grains g;
  g.add(test::box({0.0, 0.0}, 1e-3, 1e-3), m.density, 0, Motion::Fixed, {}, 0.0, dt);
  const std::uint32_t b = g.add(test::box({1e-3 + gap, 2e-4}, 1e-3, 1e-3), m.density, 0, Motion::Free, {}, 0.0, dt);
  const std::uint32_t c = g.add(test::box({0.02, 0.0}, 1e-3, 1e-3), m.density, 0, Motion::Free, {}, 0.0, dt);
  WorldSettings ws;
  ws.dt = dt;
  ws.skin = 1e-4;  // rebuilt when a grain has moved 5e-5 m
  World w(std::move(g), {m}, ws);
  DriveResult r;
  for (const Phase& ph : phases)
    for (int k = 0; k < ph.steps; ++k) {
      for (auto [i, v] : {std::pair{b, ph.vb}, std::pair{c, ph.vc}}) {
        w.grains.lin[i][1] = Vec2{v * dt, 0.0};
        for (int d = 2; d < gear::kOrder; ++d) w.grains.lin[i][d] = Vec2{};
      }
      w.step();
      if (!r.touched && w.pairs.active_count() > 0) {
        r.touched = true;
        r.builds_before_touch = w.broadphase.rebuild_count();
      }
    }
  detail::set_leave_out_apart_pairs(true);
  r.hash = state_hash(w);
  r.left_apart = w.profile.pairs_left_apart;
  return r;
}

void expect_same_bits(double gap, const std::vector<Phase>& phases, std::uint64_t builds_before_touch,
                      std::uint64_t min_left_out) {
  const DriveResult all = drive(false, gap, phases), out = drive(true, gap, phases);
  EXPECT_TRUE(all.touched);
  EXPECT_EQ(all.builds_before_touch, builds_before_touch);
  EXPECT_GE(out.left_apart, min_left_out);
  EXPECT_EQ(out.hash, all.hash);
}

}  // namespace

// dt = 2.55e-7 s here: 0.8 m/s moves a grain 2.04e-7 m per step.
TEST(ApartPairs, AGrainThatTurnsBackIsCaughtByItsMotionsThenAndNow) {
  // B goes 4.1e-5 m away from A (the pair found apart on the way, with B's motion then),
  // then 8.2e-5 m back, into A (motion from the build at most 4.1e-5: no rebuild). A
  // proof that forgot the motion at the time it was formed would still leave the pair
  // out when B reaches A.
  expect_same_bits(1e-5, {{200, 0.8, 0.0}, {400, -0.8, 0.0}}, 1, 100);
}

TEST(ApartPairs, ARebuildOfTheSameListForgetsTheProofs) {
  // B, proven apart at the build, moves 3.1e-5 m towards A; C, alone, then moves far
  // enough for a rebuild, which keeps the list (the same keys); B moves 4.1e-5 m on, into
  // A. A proof kept across the rebuild (motions measured from the new build) would leave
  // the pair out.
  expect_same_bits(4e-5, {{150, -0.8, 0.0}, {40, 0.0, 8.0}, {200, -0.8, 0.0}}, 2, 100);
}

TEST(ApartPairs, APairThatTouchesLosesItsProof) {
  // B rests at a gap of 3e-5 m and is proven apart with a slack of the whole gap (less
  // the margin), then runs into A at 8 m/s (2.04e-6 m per step): the pair is next put
  // through the kernel when B's motion exceeds the slack, when B overlaps A. B then backs
  // out along the same path, and its motion from the build shrinks below the old slack
  // again: B is apart by then, but a contact whose old proof had been kept would be left
  // out in its last state, still in contact.
  expect_same_bits(3e-5, {{5, 0.0, 0.0}, {20, -8.0, 0.0}, {30, 8.0, 0.0}}, 1, 10);
}

TEST(ApartPairs, RoundedVerticesOfANearlyFlatCornerFarFromTheOrigin) {
  // A fixed grain far from the origin (x ~ 1000) whose top is a nearly straight chain with
  // an edge of 1e-11 between two turns of 1e-7: rounded to the ulps of its coordinates,
  // that edge's direction is off by ~1e-2, and its line cuts through the grain itself. A
  // separating-axis bound that took the grain to lie behind its own edge lines reported a
  // gap of 3e-4 here, where the square above it is 2e-7 away (found by a review). The
  // square is driven down into the grain, 1e-7 per step.
  const auto run = [](bool leave_out, bool& touched, double& worst_bound_excess) {
    detail::set_leave_out_apart_pairs(leave_out);
    const double a = 1e-7, eps = 1e-11, angle = 0.001;
    const std::vector<Vec2> body = {{-1, -1}, {1, -1}, {1, 0}, {eps / 2, a}, {-eps / 2, a}, {-1, 0}};
    EXPECT_EQ(polygon_invalid_reason(body), "");
    const Vec2 up{-std::sin(angle), std::cos(angle)}, along{std::cos(angle), std::sin(angle)};
    const Vec2 at{1000.0, 300.0};
    std::vector<Vec2> grain, square;
    for (const Vec2& v : body) grain.push_back(at + v.x * along + v.y * up);
    for (const Vec2& v : test::box({0.6, 0.3 + 2e-7}, 0.6, 0.6)) square.push_back(at + v.x * along + v.y * up);
    const Material m = test::elastic_material(1e8, 0.3);
    const double dt = 0.05 * std::sqrt(m.density * 4.0 / m.contact.kn);
    Grains g;
    g.add(grain, m.density, 0, Motion::Fixed, {}, 0.0, dt);
    const std::uint32_t q = g.add(square, m.density, 0, Motion::Free, {}, 0.0, dt);
    WorldSettings ws;
    ws.dt = dt;
    ws.skin = 0.1;
    World w(std::move(g), {m}, ws);
    touched = false;
    worst_bound_excess = -INFINITY;
    for (int k = 0; k < 30; ++k) {
      w.grains.lin[q][1] = -1e-7 * up;
      for (int d = 2; d < gear::kOrder; ++d) w.grains.lin[q][d] = Vec2{};
      w.step();
      touched |= w.pairs.active_count() > 0;
      const std::vector<Vec2> p0(w.grains.world(0).begin(), w.grains.world(0).end());
      const std::vector<Vec2> p1(w.grains.world(q).begin(), w.grains.world(q).end());
      worst_bound_excess = std::max(worst_bound_excess, separation_lower_bound(p0, p1) - brute_distance(p0, p1));
    }
    detail::set_leave_out_apart_pairs(true);
    return state_hash(w);
  };
  bool touched_all = false, touched_out = false;
  double excess_all = 0.0, excess_out = 0.0;
  const std::uint64_t all = run(false, touched_all, excess_all), out = run(true, touched_out, excess_out);
  EXPECT_TRUE(touched_all);
  // brute_distance is 0 once they overlap: the bound is then <= 0 as well.
  EXPECT_LE(excess_all, 1e-12);
  EXPECT_EQ(out, all);
}

TEST(ApartPairs, NoProofForEdgesTooShortForTheirCoordinates) {
  // Two triangles 0.1 apart: proven apart, unless one has an edge so short (5e-12 at
  // coordinates ~1) that round-off decides its direction.
  const auto proven = [](double edge) {
    Grains g;
    g.add(std::vector<Vec2>{{1.0, 1.0}, {1.5, 1.0}, {1.5, 1.0 + edge}, {1.0, 1.5}}, 1.0, 0, Motion::Free, {}, 0.0, 1.0);
    g.add(std::vector<Vec2>{{1.6, 1.0}, {2.1, 1.0}, {1.6, 1.5}}, 1.0, 0, Motion::Free, {}, 0.0, 1.0);
    EXPECT_EQ(polygon_invalid_reason(g.world(0)), "");
    ApartPairs ap;
    ap.resize_motions(2);
    ap.set_motion(0, 0.0);
    ap.set_motion(1, 0.0);
    ap.begin_step(1, 1, 1, 0.05);
    ap.found_apart(0, 0, 1, g);
    return ap.left_out(0, 0, 1);
  };
  EXPECT_TRUE(proven(0.2));
  EXPECT_FALSE(proven(5e-12));
}
