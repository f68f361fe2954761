// Overlap kernel: closed forms, properties against an independent slow clip, and every
// degenerate-case rule of docs/geometry.md.
#include <iostream>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <memory>
#include <numbers>
#include <vector>

#include "../bench/overlap_walk.hpp"  // the benchmark's prototype walk (docs/performance.md)
#include "polydem/overlap.hpp"
#include "polydem/polygon.hpp"

using namespace polydem;
using Poly = std::vector<Vec2>;

namespace {

struct SplitMix64 {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
};

Poly rect(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

// Convex, CCW by construction: vertices on a circle at increasing jittered angles.
Poly random_convex(SplitMix64& r, Vec2 c, int n) {
  const double radius = r.range(0.5, 1.5), phase = r.range(0.0, 2.0 * std::numbers::pi);
  Poly p;
  for (int i = 0; i < n; ++i) {
    const double t = phase + (2.0 * std::numbers::pi / n) * (i + 0.7 * (r.uniform() - 0.5));
    p.push_back(c + Vec2{radius * std::cos(t), radius * std::sin(t)});
  }
  return p;
}

// Independent reference: Sutherland-Hodgman clip of a by every half-plane of b.
Poly slow_clip(const Poly& a, const Poly& b) {
  Poly cur = a;
  for (std::size_t k = 0; k < b.size() && !cur.empty(); ++k) {
    const Vec2 q = b[k], e = b[(k + 1) % b.size()] - q;
    Poly nxt;
    for (std::size_t i = 0; i < cur.size(); ++i) {
      const Vec2 p0 = cur[i], p1 = cur[(i + 1) % cur.size()];
      const double d0 = cross(e, p0 - q), d1 = cross(e, p1 - q);
      if (d0 >= 0) nxt.push_back(p0);
      if ((d0 >= 0) != (d1 >= 0)) nxt.push_back(p0 + (p1 - p0) * (d0 / (d0 - d1)));
    }
    cur = nxt;
  }
  return cur;
}

Poly transform(const Poly& p, double ang, Vec2 t) {
  Poly q;
  for (auto v : p) q.push_back(rotate(v, ang) + t);
  return q;
}

bool inside(const Poly& p, Vec2 x, double tol) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (cross(p[(i + 1) % p.size()] - p[i], x - p[i]) < -tol) return false;
  return true;
}

bool finite(const Overlap& o) {
  for (double v : {o.area, o.centroid.x, o.centroid.y, o.p1.x, o.p1.y, o.p2.x, o.p2.y, o.normal.x,
                   o.normal.y, o.length, o.depth})
    if (!std::isfinite(v)) return false;
  return std::abs(norm(o.normal) - 1.0) < 1e-12;
}

}  // namespace

TEST(Overlap, OffsetSquaresClosedForm) {
  for (double dx : {0.1, 0.3, 0.75}) {
    for (double dy : {0.2, 0.5, 0.9}) {
      const Poly a = rect(0, 0, 1, 1), b = rect(dx, dy, 1 + dx, 1 + dy);
      Overlap o;
      ASSERT_TRUE(intersect_convex(a, b, o));
      EXPECT_NEAR(o.area, (1 - dx) * (1 - dy), 1e-14);
      EXPECT_NEAR(o.centroid.x, 0.5 * (1 + dx), 1e-14);
      EXPECT_NEAR(o.centroid.y, 0.5 * (1 + dy), 1e-14);
      EXPECT_EQ(o.crossings, 2);
      // b's boundary enters a at (dx, 1) and leaves at (1, dy): the paper's contact line.
      EXPECT_NEAR(o.p1.x, dx, 1e-14);
      EXPECT_NEAR(o.p1.y, 1.0, 1e-14);
      EXPECT_NEAR(o.p2.x, 1.0, 1e-14);
      EXPECT_NEAR(o.p2.y, dy, 1e-14);
      const double l = std::hypot(1 - dx, 1 - dy);
      EXPECT_NEAR(o.length, l, 1e-14);
      EXPECT_NEAR(o.depth, (1 - dx) * (1 - dy) / l, 1e-14);
      EXPECT_NEAR(o.normal.x, (dy - 1) / l, 1e-14);  // from b towards a
      EXPECT_NEAR(o.normal.y, (dx - 1) / l, 1e-14);
    }
  }
}

TEST(Overlap, SquaresWithCollinearEdges) {
  // Top and bottom edges collinear with the same outward direction: the shared segments
  // belong to a's chains, the contact line is b's left edge inside a (length 1).
  const Poly a = rect(0, 0, 1, 1), b = rect(0.4, 0, 1.4, 1);
  Overlap o;
  ASSERT_TRUE(intersect_convex(a, b, o));
  EXPECT_NEAR(o.area, 0.6, 1e-15);
  EXPECT_NEAR(o.centroid.x, 0.7, 1e-15);
  EXPECT_NEAR(o.centroid.y, 0.5, 1e-15);
  EXPECT_EQ(o.crossings, 2);
  EXPECT_NEAR(o.length, 1.0, 1e-15);
  EXPECT_NEAR(o.depth, 0.6, 1e-15);
  EXPECT_NEAR(o.normal.x, -1.0, 1e-15);
  EXPECT_NEAR(o.normal.y, 0.0, 1e-15);
}

TEST(Overlap, TriangleCornerIntoSquare) {
  const Poly sq = rect(0, 0, 2, 2);
  const Poly tri{{0.5, 2.5}, {1.0, 1.5}, {1.5, 2.5}};
  Overlap o;
  ASSERT_TRUE(intersect_convex(tri, sq, o));
  // Overlap triangle (0.75,2), (1,1.5), (1.25,2): base 0.5, height 0.5.
  EXPECT_NEAR(o.area, 0.125, 1e-15);
  EXPECT_NEAR(o.centroid.x, 1.0, 1e-15);
  EXPECT_NEAR(o.centroid.y, 5.5 / 3.0, 1e-15);
  EXPECT_EQ(o.crossings, 2);
  EXPECT_NEAR(o.length, 0.5, 1e-15);
  EXPECT_NEAR(o.depth, 0.25, 1e-15);
  EXPECT_NEAR(o.normal.x, 0.0, 1e-15);  // pushes the triangle (i) up, out of the square
  EXPECT_NEAR(o.normal.y, 1.0, 1e-15);
  EXPECT_NEAR(std::min(o.p1.x, o.p2.x), 0.75, 1e-15);
  EXPECT_NEAR(std::max(o.p1.x, o.p2.x), 1.25, 1e-15);
}

TEST(Overlap, VertexExactlyOnEdge) {
  const Poly sq = rect(0, 0, 2, 2);
  // Vertices (1,0) and (1,2) lie on the square's bottom and top edges.
  const Poly tri{{1, 0}, {3, 1}, {1, 2}};
  Overlap o;
  ASSERT_TRUE(intersect_convex(tri, sq, o));
  EXPECT_NEAR(o.area, 1.5, 1e-15);
  EXPECT_EQ(o.crossings, 2);
  EXPECT_NEAR(o.length, 1.0, 1e-15);
  EXPECT_NEAR(o.normal.x, 1.0, 1e-15);
  EXPECT_NEAR(o.depth, 1.5, 1e-15);
  // A vertex touching an edge from outside: no overlap.
  const Poly poke{{0.5, 3}, {1, 2}, {1.5, 3}};
  EXPECT_FALSE(intersect_convex(poke, sq, o));
  EXPECT_EQ(o.area, 0.0);
}

TEST(Overlap, TouchingEdgesReturnFalse) {
  Overlap o;
  EXPECT_FALSE(intersect_convex(rect(0, 0, 1, 1), rect(1, 0, 2, 1), o));
  EXPECT_EQ(o.area, 0.0);
  EXPECT_FALSE(intersect_convex(rect(0, 0, 1, 1), rect(1, 0.5, 2, 1.5), o));
  EXPECT_FALSE(intersect_convex(rect(0, 0, 1, 1), rect(1, 1, 2, 2), o));  // corner only
  // Two cells of a tessellation sharing a slanted edge with bit-identical vertices.
  const Poly t1{{0, 0}, {1.3, 0.1}, {0.2, 1.7}}, t2{{1.3, 0.1}, {1.9, 1.8}, {0.2, 1.7}};
  EXPECT_FALSE(intersect_convex(t1, t2, o));
  EXPECT_FALSE(intersect_convex(t2, t1, o));
  // The same pair rigidly moved (vertices no longer bit-identical): area is round-off.
  for (int k = 0; k < 50; ++k) {
    const double ang = 0.123 * k;
    const Vec2 t{3.7 * k, -1.1 * k};
    const bool hit = intersect_convex(transform(t1, ang, t), transform(t2, ang, t), o);
    EXPECT_TRUE(finite(o));
    if (hit) {
      EXPECT_LT(o.area, 1e-12);
    }
  }
}

TEST(Overlap, ContainmentAndIdentical) {
  const Poly big = rect(0, 0, 4, 4), small = rect(2.5, 1, 3.5, 2);
  Overlap o;
  ASSERT_TRUE(intersect_convex(small, big, o));
  EXPECT_NEAR(o.area, 1.0, 1e-14);
  EXPECT_NEAR(o.centroid.x, 3.0, 1e-14);
  EXPECT_NEAR(o.centroid.y, 1.5, 1e-14);
  EXPECT_EQ(o.crossings, 0);
  // Fallback: normal along centroid(a) - centroid(b) = (1, -0.5), L = floor * sqrt(area).
  EXPECT_NEAR(o.normal.x, 1.0 / std::sqrt(1.25), 1e-14);
  EXPECT_NEAR(o.normal.y, -0.5 / std::sqrt(1.25), 1e-14);
  EXPECT_NEAR(o.length, kContactLengthFloor, 1e-14);
  EXPECT_NEAR(o.depth, 1.0 / kContactLengthFloor, 1e-14);
  Overlap r;
  ASSERT_TRUE(intersect_convex(big, small, r));
  EXPECT_NEAR(r.area, 1.0, 1e-14);
  EXPECT_NEAR(r.normal.x, -o.normal.x, 1e-14);
  EXPECT_NEAR(r.normal.y, -o.normal.y, 1e-14);

  SplitMix64 rng{7};
  for (int k = 0; k < 20; ++k) {
    const Poly p = random_convex(rng, {rng.range(-5, 5), rng.range(-5, 5)}, 3 + k % 8);
    ASSERT_TRUE(intersect_convex(p, p, o));
    EXPECT_NEAR(o.area, polygon_area(p), 1e-12);
    EXPECT_EQ(o.crossings, 0);
    EXPECT_NEAR(o.normal.x, 1.0, 1e-14);  // centroids coincide: +x by convention
    EXPECT_NEAR(o.normal.y, 0.0, 1e-14);
    EXPECT_TRUE(finite(o));
  }
}

TEST(Overlap, RandomPairsAgainstSlowClip) {
  SplitMix64 rng{20240601};
  int overlapping = 0;
  for (int it = 0; it < 4000; ++it) {
    const Poly a = random_convex(rng, {0, 0}, 3 + static_cast<int>(rng.next() % 10));
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(0.0, 2.5);
    const Poly b = random_convex(rng, {dist * std::cos(ang), dist * std::sin(ang)}, 3 + static_cast<int>(rng.next() % 10));
    Overlap o, r;
    const bool hit = intersect_convex(a, b, o);
    const bool hit_r = intersect_convex(b, a, r);
    ASSERT_TRUE(finite(o));
    const Poly ref = slow_clip(a, b);
    const double ref_area = ref.size() >= 3 ? polygon_area(ref) : 0.0;
    ASSERT_EQ(hit, ref_area > 1e-12) << it;
    ASSERT_EQ(hit, hit_r) << it;
    if (!hit) continue;
    ++overlapping;
    EXPECT_NEAR(o.area, ref_area, 1e-12);
    const Vec2 rc = polygon_centroid(ref);
    // The centroid of a sliver is ill-conditioned: round-off ~ eps R^3 / area.
    const double ctol = 1e-9 + 1e-13 / o.area;
    EXPECT_NEAR(o.centroid.x, rc.x, ctol);
    EXPECT_NEAR(o.centroid.y, rc.y, ctol);
    EXPECT_LE(o.area, std::min(polygon_area(a), polygon_area(b)) * (1 + 1e-12));
    EXPECT_TRUE(inside(a, o.centroid, 1e-12) && inside(b, o.centroid, 1e-12));
    EXPECT_EQ(o.crossings % 2, 0);
    // Symmetry: same area and depth, opposite normal.
    EXPECT_NEAR(r.area, o.area, 1e-12);
    EXPECT_NEAR(r.depth, o.depth, 1e-10);
    EXPECT_NEAR(r.normal.x, -o.normal.x, 1e-9);
    EXPECT_NEAR(r.normal.y, -o.normal.y, 1e-9);
    // Invariance under a rigid motion of both grains: area, depth invariant; normal rotates.
    const double rot = rng.range(-3, 3);
    const Vec2 tr{rng.range(-100, 100), rng.range(-100, 100)};
    Overlap m;
    ASSERT_TRUE(intersect_convex(transform(a, rot, tr), transform(b, rot, tr), m));
    EXPECT_NEAR(m.area, o.area, 1e-11);
    EXPECT_NEAR(m.depth, o.depth, 1e-9);
    const Vec2 rn = rotate(o.normal, rot), rcen = rotate(o.centroid, rot) + tr;
    EXPECT_NEAR(m.normal.x, rn.x, 1e-8);
    EXPECT_NEAR(m.normal.y, rn.y, 1e-8);
    EXPECT_NEAR(m.centroid.x, rcen.x, ctol);
    EXPECT_NEAR(m.centroid.y, rcen.y, ctol);
    // Two crossings: the contact line is the chord between the crossing points, which lie
    // on both boundaries.
    if (o.crossings == 2) {
      EXPECT_NEAR(o.length, std::max(norm(o.p2 - o.p1), kContactLengthFloor * std::sqrt(o.area)), 1e-12);
      EXPECT_TRUE(inside(a, o.p1, 1e-12) && inside(b, o.p1, 1e-12));
      EXPECT_TRUE(inside(a, o.p2, 1e-12) && inside(b, o.p2, 1e-12));
    }
  }
  EXPECT_GT(overlapping, 1000);
}

TEST(Overlap, NormalPointsFromJToIInSymmetricConfigurations) {
  SplitMix64 rng{99};
  for (int it = 0; it < 200; ++it) {
    // b is a point reflection of a: the configuration is symmetric about the midpoint.
    const Poly a = random_convex(rng, {rng.range(0.1, 1.0), rng.range(-0.5, 0.5)}, 3 + it % 8);
    Poly b;
    for (auto v : a) b.push_back(-v);
    Overlap o;
    if (!intersect_convex(a, b, o)) continue;
    EXPECT_GT(dot(o.normal, polygon_centroid(a) - polygon_centroid(b)), 0.0);
  }
}

TEST(Overlap, ContinuousUnderSmallPerturbations) {
  SplitMix64 rng{4242};
  const double eps = 1e-8;
  int tested = 0;
  for (int it = 0; it < 2000; ++it) {
    const Poly a = random_convex(rng, {0, 0}, 3 + it % 9);
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(0.0, 2.0);
    const Poly b = random_convex(rng, {dist * std::cos(ang), dist * std::sin(ang)}, 3 + it % 7);
    Overlap o, q;
    if (!intersect_convex(a, b, o)) continue;
    const Poly b2 = transform(b, eps * rng.range(-1, 1), {eps * rng.range(-1, 1), eps * rng.range(-1, 1)});
    ASSERT_TRUE(intersect_convex(a, b2, q) || o.area < 1e-6);
    ++tested;
    EXPECT_NEAR(q.area, o.area, 1e-6);
    EXPECT_NEAR(q.centroid.x, o.centroid.x, 1e-5);
    EXPECT_NEAR(q.centroid.y, o.centroid.y, 1e-5);
    const Vec2 f0 = o.normal * o.depth, f1 = q.normal * q.depth;
    EXPECT_NEAR(f1.x, f0.x, 1e-5) << it;
    EXPECT_NEAR(f1.y, f0.y, 1e-5) << it;
  }
  EXPECT_GT(tested, 500);
}

TEST(Overlap, ContinuousThroughContainment) {
  // A small tilted square slides into a big one: its last corner leaves the big square's
  // boundary, the chord shrinks to zero as it becomes fully contained, and normal * depth
  // must not jump (the fallback blends in continuously). (With the small square's edge
  // exactly parallel to the big one's, both crossings vanish at once with a finite chord:
  // that non-generic jump is inherent to the paper's chord rule, docs/geometry.md.)
  const Poly big = rect(0, 0, 4, 4);
  Vec2 prev{};
  bool first = true;
  for (int k = 0; k <= 4000; ++k) {
    const double x = 4.4 - 1.4 * k / 4000.0;  // from sticking out to fully inside
    Overlap o;
    const Poly small = transform(rect(-0.5, -0.5, 0.5, 0.5), 0.3, {x, 2.0});
    ASSERT_TRUE(intersect_convex(small, big, o));
    ASSERT_TRUE(finite(o));
    const Vec2 f = o.normal * o.depth;
    if (!first) {
      EXPECT_LT(norm(f - prev), 0.01) << k;  // steps of 3.5e-4: Lipschitz bound
    }
    prev = f;
    first = false;
  }
}

TEST(Overlap, NeverNaNOnNearDegenerateSweep) {
  const Poly a = rect(0, 0, 1, 1);
  const double tiny[] = {0.0, 1e-300, 1e-200, 1e-30, 1e-17, 1e-16, 1e-15, 1e-12, 1e-9, 1e-6};
  for (double d : tiny) {
    for (double s : {-1.0, 1.0}) {
      const double e = s * d;
      const Poly cands[] = {
          rect(1 - e, 0, 2, 1),               // edge-to-edge, barely overlapping / apart
          rect(1 - e, 1 - e, 2, 2),           // corner-to-corner
          rect(e, e, 1 + e, 1 + e),           // nearly identical
          rect(e, 0, 1 + e, 1),               // collinear top/bottom, tiny shift
          rect(0.5, -e, 1.5, 1 + e),          // nearly collinear
          rect(0.25, 0.25, 0.75, 0.75 + e),   // contained
          transform(rect(0, 0, 1, 1), e, {}), // rotated copy by a tiny angle
          transform(rect(1, 0, 2, 1), e, {}),
          Poly{{0.5, 1 - e}, {1.5, 2}, {-0.5, 2}},  // vertex near an edge
      };
      for (const Poly& b : cands) {
        Overlap o, r;
        intersect_convex(a, b, o);
        intersect_convex(b, a, r);
        EXPECT_TRUE(finite(o)) << d;
        EXPECT_TRUE(finite(r)) << d;
        EXPECT_GE(o.area, 0.0);
        EXPECT_LE(o.depth, 2.0 * std::sqrt(1.0) + 1e-12);  // bounded by sqrt(area)/floor
      }
    }
  }
}

TEST(Overlap, RejectsDisjointAndOversized) {
  Overlap o;
  EXPECT_FALSE(intersect_convex(rect(0, 0, 1, 1), rect(2, 2, 3, 3), o));
  // Bounding boxes overlap but the polygons do not.
  const Poly t1{{0, 0}, {1, 0}, {0, 1}}, t2{{1, 1}, {0.6, 1}, {1, 0.6}};
  EXPECT_FALSE(intersect_convex(t1, Poly{{1, 1}, {0.6, 1}, {1, 0.6}}, o));
  (void)t2;
  Poly huge;
  for (int i = 0; i < kMaxPolygonVertices + 1; ++i) {
    const double t = 2 * std::numbers::pi * i / (kMaxPolygonVertices + 1);
    huge.push_back({std::cos(t), std::sin(t)});
  }
  EXPECT_FALSE(intersect_convex(huge, rect(0, 0, 1, 1), o));
  EXPECT_TRUE(finite(o));
}

namespace {
// The fast path's result f against the reference (robust) path's r for the same pair:
// area, centroid, crossings, contact line and chord.
void expect_matches_reference(const Overlap& f, const Overlap& r) {
  EXPECT_NEAR(f.area, r.area, 1e-13);
  const double ctol = 1e-11 + 1e-14 / f.area;
  EXPECT_NEAR(f.centroid.x, r.centroid.x, ctol);
  EXPECT_NEAR(f.centroid.y, r.centroid.y, ctol);
  EXPECT_EQ(f.crossings, r.crossings);
  EXPECT_NEAR(f.depth, r.depth, 1e-10);
  EXPECT_NEAR(f.normal.x, r.normal.x, 1e-9);
  EXPECT_NEAR(f.normal.y, r.normal.y, 1e-9);
  EXPECT_NEAR(norm(f.p1 - r.p1), 0.0, 1e-9);
  EXPECT_NEAR(norm(f.p2 - r.p2), 0.0, 1e-9);
  EXPECT_NEAR(norm(f.chord - r.chord), 0.0, 1e-9);
}

// ... and against the independent slow clip of a by b: area and centroid.
void expect_agrees_with_reference(const Poly& a, const Poly& b, const Overlap& f, const Overlap& r) {
  const Poly ref = slow_clip(a, b);
  ASSERT_GE(ref.size(), 3u);
  EXPECT_NEAR(f.area, polygon_area(ref), 1e-12);
  const Vec2 rc = polygon_centroid(ref);
  const double clip_tol = 1e-9 + 1e-13 / f.area;  // the clip's own sliver round-off
  EXPECT_NEAR(f.centroid.x, rc.x, clip_tol);
  EXPECT_NEAR(f.centroid.y, rc.y, clip_tol);
  expect_matches_reference(f, r);
}
}  // namespace

TEST(Overlap, FastPathAgreesWithReference) {
  // Random pairs plus a sweep of near-degenerate ones: the topology-based fast path and
  // the topology-free reference (robust) path must agree.
  SplitMix64 rng{31337};
  std::vector<std::pair<Poly, Poly>> cases;
  for (int it = 0; it < 3000; ++it) {
    const Poly a = random_convex(rng, {0, 0}, 3 + it % 10);
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(0.0, 2.2);
    cases.emplace_back(a, random_convex(rng, {dist * std::cos(ang), dist * std::sin(ang)}, 3 + it % 7));
  }
  const Poly sq = rect(0, 0, 1, 1);
  for (double e : {0.0, 1e-17, -1e-17, 1e-13, -1e-13, 1e-9}) {
    cases.emplace_back(sq, rect(0.3 + e, e, 1.3, 1 + e));
    cases.emplace_back(sq, transform(sq, e, {0.2, 0.1}));
    cases.emplace_back(sq, Poly{{0.5, 1 - 0.3 - e}, {1.5, 2}, {-0.5, 2}});
    cases.emplace_back(sq, transform(rect(0, 0, 1, 1), 0.5, {1.0 - e, 0.0}));  // corner on edge
  }
  for (const auto& [a, b] : cases) {
    Overlap f, r;
    const bool hf = intersect_convex(a, b, f), hr = intersect_convex_reference(a, b, r);
    ASSERT_EQ(hf, hr);
    if (!hf) continue;
    expect_matches_reference(f, r);
  }
}

namespace {
bool same_bits(double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; }
// What intersect_convex_batch gives with line_ends false: Overlap's first eight doubles as
// q has them, and p1, p2 and the chord either as q has them or as they were (NaN here).
bool same_force_bits(const Overlap& p, const Overlap& q) {
  const double u[] = {p.area, p.centroid.x, p.centroid.y, p.normal.x, p.normal.y, p.depth, p.length};
  const double v[] = {q.area, q.centroid.x, q.centroid.y, q.normal.x, q.normal.y, q.depth, q.length};
  for (std::size_t k = 0; k < std::size(u); ++k)
    if (!same_bits(u[k], v[k])) return false;
  const double lu[] = {p.p1.x, p.p1.y, p.p2.x, p.p2.y, p.chord.x, p.chord.y};
  const double lv[] = {q.p1.x, q.p1.y, q.p2.x, q.p2.y, q.chord.x, q.chord.y};
  bool all_kept = true, all_same = true;
  for (std::size_t k = 0; k < std::size(lu); ++k) {
    all_kept = all_kept && std::isnan(lu[k]);
    all_same = all_same && same_bits(lu[k], lv[k]);
  }
  return p.crossings == q.crossings && (all_kept || all_same);
}
bool same_bits(const Overlap& p, const Overlap& q) {
  const double u[] = {p.area, p.centroid.x, p.centroid.y, p.p1.x, p.p1.y, p.p2.x, p.p2.y, p.normal.x,
                      p.normal.y, p.length, p.depth, p.chord.x, p.chord.y};
  const double v[] = {q.area, q.centroid.x, q.centroid.y, q.p1.x, q.p1.y, q.p2.x, q.p2.y, q.normal.x,
                      q.normal.y, q.length, q.depth, q.chord.x, q.chord.y};
  for (std::size_t k = 0; k < std::size(u); ++k)
    if (!same_bits(u[k], v[k])) return false;
  return p.crossings == q.crossings;
}

// Random pairs of every vertex count (3..12: both sides of the 8-vertex limit of the
// two-crossing path) plus near-degenerate ones.
std::vector<std::pair<Poly, Poly>> dispatch_cases() {
  SplitMix64 rng{777};
  std::vector<std::pair<Poly, Poly>> cases;
  for (int it = 0; it < 4000; ++it) {
    const Poly a = random_convex(rng, {rng.range(-50, 50), rng.range(-50, 50)}, 3 + it % 10);
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(0.0, 2.4);
    cases.emplace_back(a, random_convex(rng, a[0] + Vec2{dist * std::cos(ang), dist * std::sin(ang)}, 3 + (it / 10) % 10));
  }
  const Poly sq = rect(0, 0, 1, 1);
  for (double e : {0.0, 1e-17, -1e-17, 1e-13, -1e-13, 1e-9}) {
    cases.emplace_back(sq, rect(0.3 + e, e, 1.3, 1 + e));
    cases.emplace_back(sq, transform(sq, e, {0.2, 0.1}));
    cases.emplace_back(sq, Poly{{0.5, 1 - 0.3 - e}, {1.5, 2}, {-0.5, 2}});
    cases.emplace_back(sq, transform(rect(0, 0, 1, 1), 0.5, {1.0 - e, 0.0}));
  }
  return cases;
}
}  // namespace

TEST(Overlap, SimdLevelsBitIdentical) {
  // The kernel chooses SSE2 / AVX2 / AVX-512 at run time; every level must give the same
  // bits (same IEEE operations per lane, no FMA), or results would depend on the machine.
  const auto cases = dispatch_cases();
  const int best = detail::overlap_simd_level();
  std::vector<Overlap> ref(cases.size());
  std::vector<char> hit(cases.size());
  detail::set_overlap_simd_limit(0);
  ASSERT_EQ(detail::overlap_simd_level(), 0);
  for (std::size_t c = 0; c < cases.size(); ++c) {
    hit[c] = intersect_convex(cases[c].first, cases[c].second, ref[c]);
    Overlap r;
    EXPECT_EQ(intersect_convex_reference(cases[c].first, cases[c].second, r), static_cast<bool>(hit[c])) << c;
  }
  for (int level = 1; level <= best; ++level) {
    detail::set_overlap_simd_limit(level);
    ASSERT_EQ(detail::overlap_simd_level(), level);
    for (std::size_t c = 0; c < cases.size(); ++c) {
      Overlap o;
      ASSERT_EQ(intersect_convex(cases[c].first, cases[c].second, o), static_cast<bool>(hit[c])) << c;
      ASSERT_TRUE(same_bits(o, ref[c])) << "level " << level << " case " << c;
      Overlap r0, r1;
      detail::set_overlap_simd_limit(0);
      intersect_convex_reference(cases[c].first, cases[c].second, r0);
      detail::set_overlap_simd_limit(level);
      intersect_convex_reference(cases[c].first, cases[c].second, r1);
      ASSERT_TRUE(same_bits(r0, r1)) << "reference, level " << level << " case " << c;
    }
  }
  detail::set_overlap_simd_limit(-1);
  EXPECT_EQ(detail::overlap_simd_level(), best);
  // The levels this CPU lacks were not compared: say so in the log and the XML report,
  // so that a run on a CPU without AVX-512 is not mistaken for a full check.
  static const char* const names[] = {"SSE2", "AVX2", "AVX-512"};
  std::string compared;
  for (int level = 0; level <= best; ++level) compared += std::string(level ? " = " : "") + names[level];
  ::testing::Test::RecordProperty("simd_levels_compared", compared);
  std::cout << "[ info     ] SIMD levels compared bit for bit: " << compared
            << (best < 2 ? " (this CPU lacks the others: not checked here)" : "") << "\n";
}

TEST(Overlap, BatchIsBitIdenticalToPairByPair) {
  // intersect_convex_batch runs eight pairs per pass on AVX-512 and must give, pair for
  // pair, the bits of intersect_convex: every vertex count 3..12 (the batch hands > 8 and
  // < 3 to the scalar kernel), near-degenerate cases (exact zeros, touching, ties),
  // inputs with NaN, infinity, coordinates beyond the lanes' range and signed zeros,
  // every tail length of a pass (batches of 1..17 pairs), both side-matrix variants
  // (with and without VBMI2) and every SIMD cap (below AVX-512 the batch is the plain
  // loop). Fails on any lane mix-up, a wrong transpose, a reordered sum or a field left
  // unwritten (the outputs are poisoned, hit with both values).
  auto cases = dispatch_cases();
  SplitMix64 rng{4242};
  for (int it = 0; it < 3000; ++it) {  // shallow, step-like overlaps: mostly two crossings
    const int n = 4 + it % 5, m = 4 + (it / 5) % 5;
    const Poly a = random_convex(rng, {rng.range(-5, 5), rng.range(-5, 5)}, n);
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(1.4, 2.6);
    cases.emplace_back(a, random_convex(rng, a[0] + Vec2{dist * std::cos(ang), dist * std::sin(ang)}, m));
  }
  const Poly tiny = {{0, 0}, {1, 0}};  // too few vertices: rejected by both
  cases.emplace_back(tiny, rect(0, 0, 1, 1));
  cases.emplace_back(rect(0, 0, 1, 1), tiny);
  // Non-finite and extreme inputs, each overlapping and apart, NaN at vertex 0 and at a
  // middle vertex (where a min/max reduction would drop it from the box).
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const Poly sq = rect(0, 0, 1, 1), near = rect(0.5, 0.25, 1.5, 1.25), far = rect(3, 3, 4, 4);
  for (double bad : {nan, -nan, inf, -inf, 1e200, -1e200, 1e151}) {
    for (int at : {0, 2}) {
      Poly p = sq;
      p[at].x = bad;
      cases.emplace_back(p, near);
      cases.emplace_back(near, p);
      cases.emplace_back(p, far);
      Poly q = near;
      q[at].y = bad;
      cases.emplace_back(sq, q);
    }
  }
  cases.emplace_back(rect(-0.0, -0.0, 1, 1), rect(0.5, -0.0, 1.5, 1));
  cases.emplace_back(rect(-0.0, 0.0, 1, 1), rect(-0.5, -0.0, 0.5, 0.5));
  // Outside the contract (concave, clockwise), with finite coordinates: whatever the
  // result, the lanes must reach it by the scalar kernel's rules. These reach the
  // many-crossings checks with a crossing structure no convex pair has, and fail them.
  const Poly chevron = {{0, 0}, {2, 0}, {1, 0.5}, {2, 1}, {0, 1}};
  const Poly star = {{0, -2}, {0.3, -0.3}, {2, 0}, {0.3, 0.3}, {0, 2}, {-0.3, 0.3}, {-2, 0}, {-0.3, -0.3}};
  for (double dx : {-0.7, 0.1, 0.6, 1.3}) {
    for (const Poly& p : {chevron, star, Poly(sq.rbegin(), sq.rend())}) {
      const Poly q = transform(rect(0, 0, 1.2, 1.7), 0.3, {dx, -0.4});
      cases.emplace_back(p, q);
      cases.emplace_back(q, p);
    }
  }
  std::vector<Overlap> ref(cases.size());
  std::vector<char> hit(cases.size());
  std::vector<std::size_t> chunks;
  for (std::size_t k = 1; k <= 17; ++k) chunks.push_back(k);
  chunks.push_back(cases.size());
  const int best = detail::overlap_simd_level();
  for (int level = 0; level <= best; ++level) {
    // The reference at the same SIMD level: the levels agree bit for bit on finite
    // input (SimdLevelsBitIdentical), not on the NaN that NaN input propagates.
    detail::set_overlap_simd_limit(level);
    std::size_t hits = 0;
    for (std::size_t c = 0; c < cases.size(); ++c) {
      hit[c] = intersect_convex(cases[c].first, cases[c].second, ref[c]);
      hits += hit[c] ? 1 : 0;
    }
    ASSERT_GT(hits, cases.size() / 3);  // the cases exercise overlaps, not only rejections
    for (bool vbmi2 : {true, false}) {
      detail::set_overlap_batch_vbmi2(vbmi2);
      std::size_t settled = 0;
      for (std::size_t chunk : chunks) {
        for (std::size_t s = 0; s < cases.size(); s += chunk) {
          const std::size_t e = std::min(cases.size(), s + chunk);
          std::vector<OverlapQuery> q;
          for (std::size_t c = s; c < e; ++c) q.push_back({cases[c].first, cases[c].second});
          for (bool poison_hit : {false, true}) {
            std::vector<Overlap> out(q.size());
            std::unique_ptr<bool[]> h(new bool[q.size()]);
            for (std::size_t k = 0; k < q.size(); ++k) {
              h[k] = poison_hit;
              Overlap& o = out[k];
              o.area = o.centroid.x = o.centroid.y = o.p1.x = o.p1.y = o.p2.x = o.p2.y = o.normal.x = o.normal.y =
                  o.length = o.depth = o.chord.x = o.chord.y = nan;
              o.crossings = -7;
            }
            std::vector<Overlap> force_only = out;
            std::unique_ptr<bool[]> hf(new bool[q.size()]);
            for (std::size_t k = 0; k < q.size(); ++k) hf[k] = poison_hit;
            settled += intersect_convex_batch(q, out.data(), h.get());
            intersect_convex_batch(q, force_only.data(), hf.get(), nullptr, nullptr, nullptr, /*line_ends=*/false);
            for (std::size_t c = s; c < e; ++c) {
              ASSERT_EQ(h[c - s], static_cast<bool>(hit[c]))
                  << "level " << level << " vbmi2 " << vbmi2 << " chunk " << chunk << " case " << c;
              ASSERT_TRUE(same_bits(out[c - s], ref[c]))
                  << "level " << level << " vbmi2 " << vbmi2 << " chunk " << chunk << " case " << c;
              ASSERT_EQ(hf[c - s], static_cast<bool>(hit[c])) << "line_ends false, case " << c;
              ASSERT_TRUE(same_force_bits(force_only[c - s], ref[c])) << "line_ends false, case " << c;
              if (!hit[c]) ASSERT_TRUE(same_bits(force_only[c - s], ref[c])) << "line_ends false, no overlap " << c;
            }
          }
        }
      }
      // The vector lanes, not the scalar hand-over, must settle most pairs (36 passes over
      // the cases, about half of them two-crossing or apart); none without the lanes.
      if (detail::overlap_batch_lanes())
        EXPECT_GT(settled, 2 * chunks.size() * cases.size() / 2) << "lanes settled " << settled;
      else
        EXPECT_EQ(settled, 0u);
      ::testing::Test::RecordProperty(
          "batch_lanes_settled_level" + std::to_string(level) + (vbmi2 ? "_vbmi2" : "_plain"), std::to_string(settled));
    }
  }
  detail::set_overlap_simd_limit(-1);
  detail::set_overlap_batch_vbmi2(true);
}

// The walk from the last step's crossings (docs/geometry.md, "The last step's crossings").
// Puts the SIMD cap back when a test ends, also after a failed ASSERT.
struct SimdCapReset {
  ~SimdCapReset() { detail::set_overlap_simd_limit(-1); }
};
// Shallow pairs as a dense step has them, mostly two crossings.
std::vector<std::pair<Poly, Poly>> shallow_pairs(int count, std::uint64_t seed) {
  SplitMix64 rng{seed};
  std::vector<std::pair<Poly, Poly>> out;
  for (int it = 0; it < count; ++it) {
    const int n = 3 + it % 6, m = 3 + (it / 6) % 6;
    const Poly a = random_convex(rng, {rng.range(-5, 5), rng.range(-5, 5)}, n);
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(1.6, 2.6);
    out.emplace_back(a, random_convex(rng, a[0] + Vec2{dist * std::cos(ang), dist * std::sin(ang)}, m));
  }
  return out;
}

// intersect_convex_batch over q, from the hints `in` (none: nullptr).
struct BatchRun {
  std::vector<Overlap> out;
  std::vector<char> hit;
  std::vector<std::uint16_t> hint;
  std::size_t settled = 0;  // by the vector lanes
};
// Each run is checked against one without the line ends (line_ends false, over results
// poisoned with NaN): the same verdicts, hints and first eight doubles.
BatchRun run_batch(const std::vector<OverlapQuery>& q, const std::uint16_t* in) {
  BatchRun r{std::vector<Overlap>(q.size()), std::vector<char>(q.size()), std::vector<std::uint16_t>(q.size())};
  std::unique_ptr<bool[]> hit(new bool[q.size()]);
  r.settled = intersect_convex_batch(q, r.out.data(), hit.get(), nullptr, in, r.hint.data());
  for (std::size_t k = 0; k < q.size(); ++k) r.hit[k] = hit[k];
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Overlap poisoned;
  poisoned.p1 = poisoned.p2 = poisoned.chord = Vec2{nan, nan};
  std::vector<Overlap> lean(q.size(), poisoned);
  std::vector<std::uint16_t> lean_hint(q.size());
  std::unique_ptr<bool[]> lean_hit(new bool[q.size()]);
  intersect_convex_batch(q, lean.data(), lean_hit.get(), nullptr, in, lean_hint.data(), /*line_ends=*/false);
  for (std::size_t k = 0; k < q.size(); ++k) {
    EXPECT_EQ(lean_hit[k], hit[k]) << "line_ends false, pair " << k;
    EXPECT_EQ(lean_hint[k], r.hint[k]) << "line_ends false, pair " << k;
    EXPECT_TRUE(same_force_bits(lean[k], r.out[k])) << "line_ends false, pair " << k;
  }
  return r;
}

// Every hint value (the flag with all 12 bits) for pair p, in the lanes (4096 copies of the
// pair at once) and one by one: each must give an overlap with the bits of want(hint) and
// the next hint `next_hint`.
template <class Want>
void check_every_hint(const OverlapQuery& p, Want want, std::uint16_t next_hint, const std::string& where) {
  std::vector<std::uint16_t> all(4096), next(4096);
  for (std::size_t v = 0; v < all.size(); ++v) all[v] = static_cast<std::uint16_t>(kOverlapHintValid | v);
  std::vector<OverlapQuery> same(all.size(), p);
  std::vector<Overlap> o(all.size());
  std::unique_ptr<bool[]> h(new bool[all.size()]);
  intersect_convex_batch(same, o.data(), h.get(), nullptr, all.data(), next.data());
  for (std::size_t v = 0; v < all.size(); ++v) {
    ASSERT_TRUE(h[v] && same_bits(o[v], want(all[v])) && next[v] == next_hint)
        << where << " hint " << all[v] << " (next " << next_hint << ")";
    Overlap s;
    std::uint16_t n1 = 1;
    ASSERT_TRUE(intersect_convex(p.a, p.b, s, all[v], n1) && same_bits(s, want(all[v])) && n1 == next_hint)
        << "scalar, " << where << " hint " << all[v];
  }
}

TEST(OverlapWalk, TheTrueHintGivesTheSearchsBitsAndEveryOtherHintIsRefused) {
  // A pair's hint names the two crossings of its last overlap. Where the matrices hold
  // no exact zero, the certified walk and the full search take the same formulas, so the
  // hint must change no bit; and only the true crossings may certify: every other hint
  // (all 4096 values with the flag, most of them impossible, some with swapped roles or
  // indices past the vertex counts) must fall back to the search and give its bits. The
  // lanes (level 2) and the scalar kernel (every level: its loaders and matrices differ
  // per level) must agree on results and hints. Fails if the certificate skips a
  // crossing's sign check or both chain checks (tried), or if the lanes and the scalar
  // rule differ on these pairs.
  const SimdCapReset reset;
  auto cases = shallow_pairs(900, 77);
  // And crosses of two thin rectangles at random angles: four crossings, where a hint
  // naming two real crossings is refused only by the chain checks.
  SplitMix64 rng{78};
  for (int it = 0; it < 60; ++it) {
    const Vec2 c{rng.range(-3, 3), rng.range(-3, 3)};
    const Poly bar = rect(-1.0, -0.2, 1.0, 0.2);
    cases.emplace_back(transform(bar, rng.range(0, 3.2), c), transform(bar, rng.range(0.6, 2.5), c));
  }
  std::vector<OverlapQuery> q;
  for (const auto& c : cases) q.push_back({c.first, c.second});
  const std::size_t np = q.size();
  const int best = detail::overlap_simd_level();
  for (int level = 0; level <= best; ++level) {
    detail::set_overlap_simd_limit(level);
    const BatchRun r0 = run_batch(q, nullptr);
    std::size_t hinted = 0;
    for (std::size_t k = 0; k < np; ++k) {
      Overlap o;
      std::uint16_t next = 1;
      ASSERT_EQ(intersect_convex(q[k].a, q[k].b, o, 0, next), r0.hit[k]) << "level " << level << " pair " << k;
      ASSERT_TRUE(same_bits(o, r0.out[k])) << "level " << level << " pair " << k;
      ASSERT_EQ(next, r0.hint[k]) << "level " << level << " pair " << k;
      hinted += r0.hint[k] != 0;
      if (r0.hint[k] != 0) ASSERT_TRUE(r0.hit[k] && r0.out[k].crossings == 2);
    }
    ASSERT_GT(hinted, np / 5) << "the cases must exercise the walk";
    const BatchRun r1 = run_batch(q, r0.hint.data());
    for (std::size_t k = 0; k < np; ++k) {
      ASSERT_EQ(r1.hit[k], r0.hit[k]) << "level " << level << " pair " << k;
      ASSERT_TRUE(same_bits(r1.out[k], r0.out[k])) << "level " << level << " pair " << k;
      ASSERT_EQ(r1.hint[k], r0.hint[k]) << "level " << level << " pair " << k;
    }
    // Every other hint, for 24 hinted pairs, and every hint for 24 pairs with four
    // crossings (no hint of their own).
    std::size_t tried = 0;
    for (std::size_t k = 0; k < np && tried < 24; ++k) {
      if (r0.hint[k] == 0) continue;
      ++tried;
      ASSERT_NO_FATAL_FAILURE(check_every_hint(
          q[k], [&](std::uint16_t) -> const Overlap& { return r0.out[k]; }, r0.hint[k],
          "level " + std::to_string(level) + " pair " + std::to_string(k)));
    }
    ASSERT_EQ(tried, 24u);
    tried = 0;
    for (std::size_t k = 0; k < np && tried < 24; ++k) {
      if (!r0.hit[k] || r0.out[k].crossings < 4) continue;
      ++tried;
      ASSERT_NO_FATAL_FAILURE(check_every_hint(
          q[k], [&](std::uint16_t) -> const Overlap& { return r0.out[k]; }, 0,
          "level " + std::to_string(level) + " pair " + std::to_string(k)));
    }
    ASSERT_EQ(tried, 24u);
  }
  detail::set_overlap_simd_limit(-1);
}

TEST(OverlapWalk, WidePairsKeepTheirCrossingsAndTheirLanesGiveTheScalarBits) {
  // Pairs with a polygon of 9..16 vertices (has_wide_hints: docs/geometry.md, "Wide
  // pairs"): the general path leaves the hint of two proper crossings, in the wide format;
  // with it, the walk decides, by other formulas (the two-crossing sums, not the chain
  // assembly), so its bits may differ but not its overlap beyond round-off (an
  // independent check of both). Only the true crossings may certify: every other hint
  // value gives the general path's bits. The sixteen-vertex lanes (batch_wide, 4096
  // copies of a pair at once) and the scalar kernel must agree bit for bit at every SIMD
  // level. Fails if the general path leaves a wrong hint, if the wide hint is decoded
  // with another lb or la, or if the lanes and the scalar walk differ.
  const SimdCapReset reset;
  SplitMix64 rng{91};
  std::vector<std::pair<Poly, Poly>> cases;
  for (int it = 0; it < 600; ++it) {
    const int wide = 9 + it % 8, other = 3 + (it / 8) % 14;
    const Poly w = random_convex(rng, {rng.range(-5, 5), rng.range(-5, 5)}, wide);
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(1.6, 2.6);
    const Poly o = random_convex(rng, w[0] + Vec2{dist * std::cos(ang), dist * std::sin(ang)}, other);
    if (it % 2)
      cases.emplace_back(w, o);
    else
      cases.emplace_back(o, w);
  }
  const int best = detail::overlap_simd_level();
  std::vector<OverlapQuery> q;
  for (const auto& c : cases) {
    ASSERT_TRUE(has_wide_hints(c.first.size(), c.second.size()));
    q.push_back({c.first, c.second});
  }
  const std::size_t np = q.size();
  for (int level = 0; level <= best; ++level) {
    detail::set_overlap_simd_limit(level);
    const BatchRun r0 = run_batch(q, nullptr);
    const std::size_t hinted =
        static_cast<std::size_t>(std::count_if(r0.hint.begin(), r0.hint.end(), [](std::uint16_t h) { return h != 0; }));
    for (std::size_t k = 0; k < np; ++k) {
      if (r0.hint[k] == 0) continue;
      ASSERT_TRUE(r0.hit[k] && r0.out[k].crossings == 2) << "level " << level << " pair " << k;
      ASSERT_EQ(r0.hint[k] & ~std::uint16_t{0x0fff}, kOverlapHintValid) << "pair " << k;
    }
    ASSERT_GT(hinted, np / 10) << "the cases must exercise the wide hints";
    const BatchRun r1 = run_batch(q, r0.hint.data());
    std::size_t walked_bits = 0;  // hinted pairs whose bits the walk changed
    for (std::size_t k = 0; k < np; ++k) {
      ASSERT_EQ(r1.hint[k], r0.hint[k]) << "level " << level << " pair " << k;
      ASSERT_EQ(r1.hit[k], r0.hit[k]) << "level " << level << " pair " << k;
      if (r0.hint[k] == 0) {
        ASSERT_TRUE(same_bits(r1.out[k], r0.out[k])) << "level " << level << " pair " << k;
      } else {
        // The kernel's round-off: Green sums about a[0], R from the overlap (as the
        // two-crossing tests above and bench_overlap's walk check take it).
        double r = 0.0;
        for (const Vec2& v : q[k].a) r = std::max(r, norm(v - q[k].a[0]));
        for (const Vec2& v : q[k].b) r = std::max(r, norm(v - q[k].a[0]));
        const double eps = 64 * std::numeric_limits<double>::epsilon(), area = r0.out[k].area;
        EXPECT_NEAR(r1.out[k].area, area, eps * r * r) << "pair " << k;
        EXPECT_LE(norm(r1.out[k].centroid - r0.out[k].centroid), eps * r * r * r / area) << "pair " << k;
        // (The normal is the chord's direction: its crossing points carry ~eps r.)
        EXPECT_LE(norm(r1.out[k].normal - r0.out[k].normal), eps * r / r0.out[k].length) << "pair " << k;
        EXPECT_EQ(r1.out[k].crossings, 2);
        walked_bits += !same_bits(r1.out[k], r0.out[k]);
      }
      Overlap s;
      std::uint16_t next = 1;
      ASSERT_EQ(intersect_convex(q[k].a, q[k].b, s, r0.hint[k], next), r1.hit[k]) << "level " << level << " pair " << k;
      ASSERT_TRUE(same_bits(s, r1.out[k]) && next == r1.hint[k]) << "scalar, level " << level << " pair " << k;
    }
    // The walk was taken (its formulas give other last bits in most pairs), and with the
    // lanes, by the lanes: all but one or two left over per batch, and none handed back.
    EXPECT_GT(walked_bits, hinted / 2) << "level " << level;
    if (detail::overlap_batch_lanes()) EXPECT_GE(r1.settled + 2, hinted) << "level " << level;
    // Lanes with a coordinate that is NaN, infinite or beyond the lanes' range, with the
    // pair's true hint: handed to the scalar kernel, whose bits they must have.
    for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), 1e200}) {
      std::size_t k = 0;
      while (r0.hint[k] == 0) ++k;
      Poly a = cases[k].first;
      a[2].y = bad;
      std::vector<OverlapQuery> odd(8, OverlapQuery{a, cases[k].second});
      std::vector<std::uint16_t> in(8, r0.hint[k]);
      const BatchRun ro = run_batch(odd, in.data());
      Overlap s;
      std::uint16_t n1 = 1;
      const bool h = intersect_convex(a, cases[k].second, s, r0.hint[k], n1);
      for (int l = 0; l < 8; ++l)
        EXPECT_TRUE(ro.hit[l] == h && same_bits(ro.out[l], s) && ro.hint[l] == n1) << "bad " << bad << " lane " << l;
    }
    // Every hint value for 12 hinted pairs: only the true one takes the walk.
    std::size_t tried = 0;
    for (std::size_t k = 0; k < np && tried < 12; ++k) {
      if (r0.hint[k] == 0) continue;
      ++tried;
      ASSERT_NO_FATAL_FAILURE(check_every_hint(
          q[k], [&](std::uint16_t h) -> const Overlap& { return h == r0.hint[k] ? r1.out[k] : r0.out[k]; }, r0.hint[k],
          "level " + std::to_string(level) + " pair " + std::to_string(k)));
    }
    ASSERT_EQ(tried, 12u);
    // A wide pair whose boxes are apart, with a hint, in the lanes: no overlap, no hint.
    const Poly far = transform(q[0].b.size() > 8 ? cases[0].second : cases[0].first, 0.0, {40.0, 0.0});
    const Poly& near = q[0].b.size() > 8 ? cases[0].first : cases[0].second;
    std::vector<OverlapQuery> apart(8, OverlapQuery{near, far});
    std::vector<Overlap> oa(8);
    std::unique_ptr<bool[]> ha(new bool[8]);
    std::vector<std::uint16_t> in(8, kOverlapHintValid), na(8, 1);
    intersect_convex_batch(apart, oa.data(), ha.get(), nullptr, in.data(), na.data());
    for (int l = 0; l < 8; ++l) EXPECT_TRUE(!ha[l] && same_bits(oa[l], Overlap{}) && na[l] == 0) << "lane " << l;
  }
  detail::set_overlap_simd_limit(-1);
}

TEST(OverlapWalk, ACertifiedHintDecidesWhereAnExactZeroSendsTheSearchToTheGeneralPath) {
  // a's corner (0, 0) lies exactly on the line of b's edge q -> r (y = x / 4, far from the
  // overlap), so the search meets an exact zero and hands the pair to the general path.
  // b's corner p pokes through a's edge x = 1: the overlap is the triangle p, (1, 0.475),
  // (1, 0.55), area 0.075 * 0.125 / 2 (b's vertices are binary fractions, the crossings
  // not). With the hint of those
  // two crossings (b's edge 3 enters through a's edge 1, b's edge 0 leaves through it)
  // the certificate holds, and the walk's two-crossing formulas decide instead: a
  // different rule, so possibly other last bits, but the same overlap to round-off. The
  // lanes and the scalar kernel must agree bit for bit on it at every SIMD level.
  const SimdCapReset reset;
  const Poly a = rect(0, 0, 1, 1);
  const Poly b = {{0.875, 0.5}, {1.5, 0.375}, {2.0, 0.5}, {1.5, 0.75}};
  const std::uint16_t hint = kOverlapHintValid | (8 * 3 + 1) | (8 * 0 + 1) << 6;
  const double area = 0.5 * 0.075 * 0.125;
  const Vec2 centroid{(0.875 + 1.0 + 1.0) / 3.0, (0.5 + 0.475 + 0.55) / 3.0};
  // The same crossings, found by the search itself, once the zero is moved off.
  {
    Poly b_off = b;
    for (Vec2& v : b_off) v.y += 1e-9;
    Overlap o;
    std::uint16_t next = 0;
    ASSERT_TRUE(intersect_convex(a, b_off, o, 0, next));
    ASSERT_EQ(next, hint);
  }
  const int best = detail::overlap_simd_level();
  for (int level = 0; level <= best; ++level) {
    detail::set_overlap_simd_limit(level);
    Overlap searched, walked;
    std::uint16_t next_s = 1, next_w = 0;
    ASSERT_TRUE(intersect_convex(a, b, searched, 0, next_s));
    EXPECT_EQ(next_s, 0) << "the search must meet the zero and leave two crossings to the general path";
    ASSERT_TRUE(intersect_convex(a, b, walked, hint, next_w));
    EXPECT_EQ(next_w, hint);
    EXPECT_EQ(walked.crossings, 2);
    // Both to the kernel's round-off: its Green sums are taken about a[0], R = 2 from the
    // overlap, so the area carries ~eps R^2 and the centroid ~eps R^3 / area (16 eps each).
    const double eps = 16 * std::numeric_limits<double>::epsilon(), r = 2.0;
    for (const Overlap* o : {&searched, &walked}) {
      EXPECT_NEAR(o->area, area, eps * r * r);
      EXPECT_NEAR(o->centroid.x, centroid.x, eps * r * r * r / area);
      EXPECT_NEAR(o->centroid.y, centroid.y, eps * r * r * r / area);
      EXPECT_NEAR(o->normal.x, -1.0, eps);  // from b (j) into a (i)
      EXPECT_NEAR(o->normal.y, 0.0, eps);
    }
    // Eight lanes of the pair with the hint give the scalar walk's bits.
    std::vector<OverlapQuery> q(8, OverlapQuery{a, b});
    std::vector<std::uint16_t> in(8, hint), out_h(8);
    std::vector<Overlap> out(8);
    std::unique_ptr<bool[]> hit(new bool[8]);
    intersect_convex_batch(q, out.data(), hit.get(), nullptr, in.data(), out_h.data());
    for (int l = 0; l < 8; ++l) {
      EXPECT_TRUE(hit[l] && same_bits(out[l], walked) && out_h[l] == hint) << "level " << level << " lane " << l;
    }
  }
  detail::set_overlap_simd_limit(-1);
}

TEST(Overlap, BatchSettlesSeparatedPairsInItsLanes) {
  // Candidates whose boxes overlap around polygons that do not (8 % of a dense step's
  // candidate pairs): the lanes settle them without the scalar kernel when every edge of
  // b lies beyond one edge line of a. Truth from a separating line, not from the kernel:
  // b is placed a gap g beyond a's support line in a direction u (max over a of u.v + g
  // = min over b of u.w), so the two are disjoint for any g > 0 (g from 1 down to 1e-12
  // of their size); only pairs with overlapping boxes are kept.
  //  * u = the outward normal of an edge of a, as for Voronoi neighbours: all of b is
  //    beyond that edge's line, so the lanes must settle every one of them;
  //  * u at random: some edges of b span a corner of a, and those pairs may go either way;
  //  * mixed in, b inside a and a inside b (no crossing either, and no vertex of a outside
  //    b in the second case): the lanes must leave them to the scalar kernel, whose
  //    overlap is the smaller polygon whole (closed form).
  SplitMix64 rng{777};
  std::vector<std::pair<Poly, Poly>> face, any, inside;
  const auto boxes_overlap = [](const Poly& a, const Poly& b) {
    const auto box = [](const Poly& p) {
      double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
      for (const Vec2& v : p) x0 = std::min(x0, v.x), x1 = std::max(x1, v.x), y0 = std::min(y0, v.y), y1 = std::max(y1, v.y);
      return std::array<double, 4>{x0, x1, y0, y1};
    };
    const auto p = box(a), r = box(b);
    return p[1] > r[0] && r[1] > p[0] && p[3] > r[2] && r[3] > p[2];
  };
  while (face.size() < 400 || any.size() < 400) {
    const int n = 3 + static_cast<int>(rng.next() % 6), m = 3 + static_cast<int>(rng.next() % 6);
    const Poly a = random_convex(rng, {rng.range(-5, 5), rng.range(-5, 5)}, n);
    const bool normal = (rng.next() % 2) == 0;
    Vec2 u;
    if (normal) {
      const int i = static_cast<int>(rng.next() % static_cast<std::uint64_t>(n));
      const Vec2 e = a[static_cast<std::size_t>((i + 1) % n)] - a[static_cast<std::size_t>(i)];
      u = Vec2{e.y, -e.x} / norm(e);  // outward for a counter-clockwise polygon
    } else {
      const double ang = rng.range(0, 2 * std::numbers::pi);
      u = Vec2{std::cos(ang), std::sin(ang)};
    }
    Poly b = random_convex(rng, {0, 0}, m);
    double ha = -1e300, lb = 1e300;
    for (const Vec2& v : a) ha = std::max(ha, dot(u, v));
    for (const Vec2& w : b) lb = std::min(lb, dot(u, w));
    const double gap = std::pow(10.0, -static_cast<double>(rng.next() % 13));
    for (Vec2& w : b) w = w + u * (ha - lb + gap);
    if (!boxes_overlap(a, b)) continue;
    auto& set = normal ? face : any;
    if (set.size() < 400) set.emplace_back(a, b);
    if (inside.size() < 200) {  // a copy of a shrunk about its centroid, both ways round
      Poly s = a;
      const Vec2 c = polygon_centroid(a);
      for (Vec2& v : s) v = c + (v - c) * 0.5;
      inside.emplace_back(a, s);
      inside.emplace_back(s, a);
    }
  }
  if (!detail::overlap_batch_lanes()) GTEST_SKIP() << "no AVX-512 lanes: the batch is the pair-by-pair loop";
  // Face-separated pairs interleaved with containment, then the random directions.
  std::vector<const std::pair<Poly, Poly>*> src;
  for (std::size_t k = 0; k < face.size(); ++k) {
    src.push_back(&face[k]);
    if (k < inside.size()) src.push_back(&inside[k]);
  }
  for (const auto& c : any) src.push_back(&c);
  std::vector<OverlapQuery> q;
  for (const auto* c : src) q.push_back({c->first, c->second});
  std::vector<Overlap> out(q.size());
  std::unique_ptr<bool[]> hit(new bool[q.size()]);
  const std::size_t settled = intersect_convex_batch(q, out.data(), hit.get());
  // At least the face-separated pairs (proved below on their own), some of the others,
  // not all of them; the containments never (they would come out without overlap).
  EXPECT_GT(settled, face.size());
  EXPECT_LT(settled, face.size() + any.size());
  for (std::size_t k = 0; k < q.size(); ++k) {
    Overlap ref;
    const bool h = intersect_convex(src[k]->first, src[k]->second, ref);
    EXPECT_EQ(hit[k], h) << k;
    EXPECT_TRUE(same_bits(out[k], ref)) << k;
    const bool contained = src[k] >= inside.data() && src[k] < inside.data() + inside.size();
    if (contained) {
      const Poly& a = src[k]->first;
      const Poly& b = src[k]->second;
      const double small = std::min(polygon_area(a), polygon_area(b));
      EXPECT_TRUE(h) << k;
      EXPECT_NEAR(out[k].area, small, 1e-12 * small) << k;
    } else {
      EXPECT_FALSE(h) << k;
      EXPECT_TRUE(same_bits(out[k], Overlap{})) << k;
    }
  }
  // The face-separated pairs alone, a whole number of passes: every lane settles.
  q.clear();
  for (const auto& c : face) q.push_back({c.first, c.second});
  out.assign(q.size(), Overlap{});
  hit.reset(new bool[q.size()]);
  EXPECT_EQ(intersect_convex_batch(q, out.data(), hit.get()), face.size());
}

TEST(Overlap, TwoCrossingCasesAgreeWithReference) {
  // Hexagons as in the benchmark: mostly two crossings, including a chain of b with no
  // vertex (an edge of b cutting a corner of a) and the converse; compared with the
  // reference path and the independent slow clip.
  SplitMix64 rng{2025};
  int two = 0, b_edge_only = 0, a_edge_only = 0;
  for (int it = 0; it < 20000; ++it) {
    const Poly a = random_convex(rng, {rng.range(-10, 10), rng.range(-10, 10)}, 4 + it % 5);
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(0.2, 2.6);
    const Poly b = random_convex(rng, a[0] + Vec2{dist * std::cos(ang), dist * std::sin(ang)}, 3 + it % 6);
    Overlap f, r;
    const bool hf = intersect_convex(a, b, f), hr = intersect_convex_reference(a, b, r);
    ASSERT_EQ(hf, hr) << it;
    if (!hf) continue;
    SCOPED_TRACE(it);
    expect_agrees_with_reference(a, b, f, r);
    if (f.crossings != 2) continue;
    ++two;
    // Count the corner cuts: the overlap has no vertex of b / of a.
    int nb = 0, na = 0;
    for (auto v : b) nb += inside(a, v, 0.0);
    for (auto v : a) na += inside(b, v, 0.0);
    b_edge_only += nb == 0;
    a_edge_only += na == 0;
  }
  EXPECT_GT(two, 5000);
  EXPECT_GT(b_edge_only, 50);
  EXPECT_GT(a_edge_only, 50);
}

TEST(Overlap, CrossingStripsClosedForm) {
  // Two strips crossing like a plus sign: the overlap is their common rectangle, its
  // boundary crosses four times and every chain of either polygon lies on one edge
  // (chains with no vertex, twice on each polygon). Dyadic coordinates: exact results.
  const Poly a = rect(-2, -0.5, 2, 0.5);
  for (double dx : {0.0, 0.25, -0.75}) {
    const Poly b = rect(-0.5 + dx, -2, 0.25 + dx, 2);
    Overlap o;
    ASSERT_TRUE(intersect_convex(a, b, o));
    EXPECT_EQ(o.crossings, 4);
    EXPECT_EQ(o.area, 0.75);
    EXPECT_EQ(o.centroid.x, dx - 0.125);
    EXPECT_EQ(o.centroid.y, 0.0);
    // b's two chains are opposite unit segments: the chord sum vanishes, so the contact
    // line is the floor length through the centroid (docs/geometry.md, short chords).
    EXPECT_EQ(norm(o.chord), 0.0);
    EXPECT_NEAR(o.length, kContactLengthFloor * std::sqrt(0.75), 1e-15);
    EXPECT_NEAR(o.depth, o.area / o.length, 1e-15);
    EXPECT_TRUE(finite(o));
  }
}

TEST(Overlap, FourCrossingCasesAgreeWithReference) {
  // Deep overlaps of polygons of 3..8 vertices (the range of the two-crossing path, whose
  // many-crossings branch takes these): where the boundaries cross four times, the fast
  // path must give the slow clip's area and centroid and the reference path's centroid,
  // chord and contact line. Both orders of the crossings along b (b's vertex 0 inside a
  // or not) and chains without a vertex occur.
  SplitMix64 rng{4444};
  int four = 0, b_start_inside = 0, b_start_outside = 0, vertexless_chain = 0;
  for (int it = 0; it < 40000; ++it) {
    const Poly a = random_convex(rng, {rng.range(-10, 10), rng.range(-10, 10)}, 3 + it % 6);
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(0.0, 0.8);
    const Poly b = random_convex(rng, a[0] + Vec2{dist * std::cos(ang), dist * std::sin(ang)}, 3 + (it / 6) % 6);
    Overlap f, r;
    const bool hf = intersect_convex(a, b, f), hr = intersect_convex_reference(a, b, r);
    ASSERT_EQ(hf, hr) << it;
    if (!hf || f.crossings != 4) continue;
    ++four;
    SCOPED_TRACE(it);
    expect_agrees_with_reference(a, b, f, r);
    (inside(a, b[0], 0.0) ? b_start_inside : b_start_outside) += 1;
    // Four crossings make two chains of each polygon; a chain has a vertex where a run
    // of the polygon's vertices (cyclically consecutive) lies inside the other.
    const auto runs_inside = [](const Poly& p, const Poly& q) {
      int runs = 0;
      for (std::size_t k = 0; k < p.size(); ++k)
        runs += inside(q, p[k], 0.0) && !inside(q, p[(k + p.size() - 1) % p.size()], 0.0);
      return runs;
    };
    vertexless_chain += (runs_inside(b, a) < 2 || runs_inside(a, b) < 2);
  }
  // (This seed gives 2421 cases: 304 / 2117 by b's vertex 0; in every one some chain
  // has no vertex. Four chains with a vertex each: CrossingRhombiClosedForm.)
  EXPECT_GT(four, 1500);
  EXPECT_GT(b_start_inside, 150);
  EXPECT_GT(b_start_outside, 1000);
  EXPECT_GT(vertexless_chain, 1000);
  ::testing::Test::RecordProperty("four_crossing_cases", std::to_string(four));
}

TEST(Overlap, FourCrossingsCuttingCornersClosedForm) {
  // A band along the anti-diagonal whose long edges cut off the square's corners at
  // vertex 0 (-1, -1) and vertex 2 (1, 1): four crossings, two of them on each long edge
  // of the band, and at vertex 0 the crossing edges' indices wrap (b enters a through
  // a's edge 3 and leaves through a's edge 0). Both polygons as a and as b, every
  // starting vertex of the band. Overlap: the square minus two right triangles with legs
  // 2 - sqrt(2): area 4 sqrt(2) - 2, centroid 0.
  const Poly a = rect(-1, -1, 1, 1);
  const Vec2 u = Vec2{1, -1} / std::sqrt(2.0), v = Vec2{1, 1} / std::sqrt(2.0);
  const Poly band = {-3.0 * u - v, 3.0 * u - v, 3.0 * u + v, -3.0 * u + v};
  for (int rot = 0; rot < 4; ++rot) {
    // Rotating the band's vertex list changes which of its edges comes first.
    Poly b(band.begin() + rot, band.end());
    b.insert(b.end(), band.begin(), band.begin() + rot);
    for (const auto& [p, q] : {std::pair{a, b}, std::pair{b, a}}) {
      Overlap o;
      ASSERT_TRUE(intersect_convex(p, q, o)) << rot;
      EXPECT_EQ(o.crossings, 4) << rot;
      EXPECT_NEAR(o.area, 4.0 * std::sqrt(2.0) - 2.0, 1e-14) << rot;
      EXPECT_NEAR(o.centroid.x, 0.0, 1e-14) << rot;
      EXPECT_NEAR(o.centroid.y, 0.0, 1e-14) << rot;
      EXPECT_NEAR(norm(o.chord), 0.0, 1e-14) << rot;  // b's two chains: opposite, equal
    }
  }
}

TEST(Overlap, CrossingRhombiClosedForm) {
  // Two rhombi, diagonals 4 and 1, one turned by 90 degrees: each has its two short-
  // diagonal vertices inside the other, so the boundaries cross four times and every
  // chain of either polygon has one vertex. The overlap is the octagon through those
  // four vertices and the crossings (+-0.4, +-0.4): area 4 x 0.2 = 0.8, centroid 0.
  const Poly a = {{-2, 0}, {0, -0.5}, {2, 0}, {0, 0.5}};
  const Poly b = {{-0.5, 0}, {0, -2}, {0.5, 0}, {0, 2}};
  for (const auto& [p, q] : {std::pair{a, b}, std::pair{b, a}}) {
    Overlap o;
    ASSERT_TRUE(intersect_convex(p, q, o));
    EXPECT_EQ(o.crossings, 4);
    EXPECT_NEAR(o.area, 0.8, 1e-15);
    EXPECT_NEAR(o.centroid.x, 0.0, 1e-15);
    EXPECT_NEAR(o.centroid.y, 0.0, 1e-15);
    EXPECT_NEAR(norm(o.chord), 0.0, 1e-15);  // four chains, symmetric: they cancel
    Overlap r;
    ASSERT_TRUE(intersect_convex_reference(p, q, r));
    expect_matches_reference(o, r);
  }
}

namespace {
// A regular polygon of k vertices, circumradius r, turned by phase, centred at c.
Poly regular(int k, double r, double phase, Vec2 c) {
  Poly p;
  for (int i = 0; i < k; ++i) {
    const double t = phase + 2.0 * std::numbers::pi * i / k;
    p.push_back(c + Vec2{r * std::cos(t), r * std::sin(t)});
  }
  return p;
}
}  // namespace

TEST(Overlap, ManyCrossingsClosedForm) {
  // Regular polygons and their turned copies, whose boundaries cross 6, 8 and 12 times
  // (docs/geometry.md, "Four and more crossings"). The overlap is the regular 2k-gon
  // bounded by both polygons' edge lines, apothem a = R cos(pi / k): area
  // 2k a^2 tan(pi / 2k), centroid the common centre, and the chords of the k chains of b
  // cancel (S = 0: the floor length through the centroid). Off the axes and away from the
  // origin, so that no side value is exactly 0; every pair also in the eight lanes.
  const Vec2 c{3.7, -1.2};
  struct Case {
    int k;
    double turn;
  };
  std::vector<std::pair<Poly, Poly>> pairs;
  for (const Case& cs : {Case{3, std::numbers::pi / 3}, Case{4, std::numbers::pi / 4}, Case{6, std::numbers::pi / 6}}) {
    const Poly a = regular(cs.k, 1.0, 0.3, c), b = regular(cs.k, 1.0, 0.3 + cs.turn, c);
    for (const auto& [p, q] : {std::pair{a, b}, std::pair{b, a}}) {
      SCOPED_TRACE(cs.k);
      Overlap o;
      ASSERT_TRUE(intersect_convex(p, q, o));
      EXPECT_EQ(o.crossings, 2 * cs.k);
      const double apothem = std::cos(std::numbers::pi / cs.k);
      const double area = 2 * cs.k * apothem * apothem * std::tan(std::numbers::pi / (2 * cs.k));
      EXPECT_NEAR(o.area, area, 1e-14 * area);
      EXPECT_NEAR(o.centroid.x, c.x, 1e-14);
      EXPECT_NEAR(o.centroid.y, c.y, 1e-14);
      EXPECT_NEAR(norm(o.chord), 0.0, 1e-14);
      EXPECT_NEAR(o.length, kContactLengthFloor * std::sqrt(o.area), 1e-14);
      EXPECT_TRUE(finite(o));
      Overlap r;
      ASSERT_TRUE(intersect_convex_reference(p, q, r));
      expect_matches_reference(o, r);
      pairs.emplace_back(p, q);
    }
  }
  std::vector<OverlapQuery> q;
  for (const auto& pq : pairs) q.push_back({pq.first, pq.second});
  std::vector<Overlap> out(q.size());
  std::unique_ptr<bool[]> hit(new bool[q.size()]);
  intersect_convex_batch(q, out.data(), hit.get());
  for (std::size_t k = 0; k < q.size(); ++k) {
    Overlap ref;
    EXPECT_EQ(hit[k], intersect_convex(pairs[k].first, pairs[k].second, ref)) << k;
    EXPECT_TRUE(same_bits(out[k], ref)) << k;
  }
}

TEST(Overlap, BatchSettlesManyCrossingPairsInItsLanes) {
  // Deep overlaps of polygons of 3..8 vertices with four to eight crossings: the eight
  // lanes settle them (those with a long enough chord; a short one is the scalar
  // kernel's rule) with the bits of intersect_convex, whose many-crossings branch agrees
  // with the slow clip and the reference path. Passes of such pairs only, and the same
  // pairs mixed one in eight among two-crossing ones (most passes then have one lane
  // with more crossings than the others).
  SplitMix64 rng{8080};
  std::vector<std::pair<Poly, Poly>> many, two;
  int by_count[13] = {};
  while (many.size() < 800 || two.size() < 5600) {
    const int n = 3 + static_cast<int>(rng.next() % 6), m = 3 + static_cast<int>(rng.next() % 6);
    const Poly a = random_convex(rng, {rng.range(-10, 10), rng.range(-10, 10)}, n);
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(0.0, 1.6);
    const Poly b = random_convex(rng, a[0] + Vec2{dist * std::cos(ang), dist * std::sin(ang)}, m);
    Overlap o;
    if (!intersect_convex(a, b, o)) continue;
    if (o.crossings >= 4 && many.size() < 800) {
      SCOPED_TRACE(many.size());
      Overlap r;
      ASSERT_TRUE(intersect_convex_reference(a, b, r));
      expect_agrees_with_reference(a, b, o, r);
      ++by_count[std::min(o.crossings, 12)];
      many.emplace_back(a, b);
    } else if (o.crossings == 2 && two.size() < 5600) {
      two.emplace_back(a, b);
    }
  }
  // Four crossings take one more round in the lanes, six two (this seed: 715 and 82 of
  // them, and 3 with eight crossings).
  EXPECT_GT(by_count[4], 400);
  EXPECT_GT(by_count[6], 50);
  if (!detail::overlap_batch_lanes()) GTEST_SKIP() << "no AVX-512 lanes: the batch is the pair-by-pair loop";
  const auto run = [](const std::vector<const std::pair<Poly, Poly>*>& src) {
    std::vector<OverlapQuery> q;
    for (const auto* c : src) q.push_back({c->first, c->second});
    std::vector<Overlap> out(q.size());
    std::unique_ptr<bool[]> hit(new bool[q.size()]);
    const std::size_t settled = intersect_convex_batch(q, out.data(), hit.get());
    std::size_t long_chords = 0;
    for (std::size_t k = 0; k < q.size(); ++k) {
      Overlap ref;
      EXPECT_EQ(hit[k], intersect_convex(src[k]->first, src[k]->second, ref)) << k;
      EXPECT_TRUE(same_bits(out[k], ref)) << k;
      long_chords += ref.crossings != 2 && norm(ref.chord) >= kContactLengthFloor * std::sqrt(ref.area);
    }
    return std::pair{settled, long_chords};
  };
  std::vector<const std::pair<Poly, Poly>*> alone, mixed;
  for (const auto& c : many) alone.push_back(&c);
  for (std::size_t k = 0; k < many.size(); ++k) {
    mixed.push_back(&many[k]);
    for (std::size_t j = 7 * k; j < 7 * k + 7; ++j) mixed.push_back(&two[j]);
  }
  const auto [settled_alone, long_alone] = run(alone);
  // Every pair with a long chord is settled in the lanes, and nothing else.
  EXPECT_EQ(settled_alone, long_alone);
  EXPECT_GT(long_alone, many.size() * 3 / 4);
  const auto [settled_mixed, long_mixed] = run(mixed);
  EXPECT_EQ(long_mixed, long_alone);
  EXPECT_GE(settled_mixed, long_mixed + two.size() * 95 / 100);
}

TEST(Overlap, ManyCrossingsAtRoundOffTies) {
  // A band whose two long edges cut the corners (1, 1) and (-1, -1) of a square at a
  // distance delta from them (four crossings, two pairs of them a few ulps apart for the
  // smallest delta; for delta = 0 the square is inside the band up to round-off), turned
  // and moved so that the side values round differently in the two matrices: where they
  // disagree about the topology, the many-crossings branch (and the lanes) must hand the
  // pair to the general path, which must agree with the reference path; the lanes must
  // give the scalar kernel's bits in every case.
  const Poly sq = rect(-1, -1, 1, 1);
  const Vec2 u = Vec2{1, -1} / std::sqrt(2.0), v = Vec2{1, 1} / std::sqrt(2.0);
  SplitMix64 rng{99};
  std::vector<std::pair<Poly, Poly>> cases;
  for (double delta : {0.0, 1e-17, 1e-16, 3e-16, 1e-15, 1e-14, 1e-12, 1e-9}) {
    for (int rep = 0; rep < 40; ++rep) {
      const double h1 = std::sqrt(2.0) * (1 - delta * rng.range(0.5, 1.5));
      const double h2 = std::sqrt(2.0) * (1 - delta * rng.range(0.5, 1.5));
      const Poly band = {-3.0 * u - h2 * v, 3.0 * u - h2 * v, 3.0 * u + h1 * v, -3.0 * u + h1 * v};
      const double rot = rng.range(-3, 3);
      const Vec2 tr{rng.range(-20, 20), rng.range(-20, 20)};
      cases.emplace_back(transform(sq, rot, tr), transform(band, rot, tr));
      cases.emplace_back(transform(band, rot, tr), transform(sq, rot, tr));
    }
  }
  std::vector<OverlapQuery> q;
  for (const auto& c : cases) q.push_back({c.first, c.second});
  std::vector<Overlap> out(q.size());
  std::unique_ptr<bool[]> hit(new bool[q.size()]);
  intersect_convex_batch(q, out.data(), hit.get());
  int four = 0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE(k);
    Overlap f, r;
    ASSERT_TRUE(intersect_convex_reference(cases[k].first, cases[k].second, r));
    // (Before 2026-12-13 the general path lost 6 of these: a square within ulps of
    // containment in the band came out as no overlap, see chains_core.)
    ASSERT_TRUE(intersect_convex(cases[k].first, cases[k].second, f));
    EXPECT_NEAR(f.area, r.area, 1e-12);
    EXPECT_NEAR(f.centroid.x, r.centroid.x, 1e-11);
    EXPECT_NEAR(f.centroid.y, r.centroid.y, 1e-11);
    EXPECT_NEAR(f.depth, r.depth, 1e-11);
    EXPECT_TRUE(finite(f));
    EXPECT_EQ(hit[k], true);
    EXPECT_TRUE(same_bits(out[k], f));
    four += f.crossings == 4;
  }
  EXPECT_GT(four, static_cast<int>(cases.size()) / 2);
}

// The walk from known crossings (bench/overlap_walk.hpp), a prototype the benchmarks
// measure: its certificate must refuse every guess but the true one, and the true one
// must give the overlap of the independent clip. Random convex pairs of 3-8 vertices,
// near the origin and 1000 sizes away from it.
TEST(OverlapWalk, AcceptsOnlyTheTrueCrossingsAndGivesTheClipsOverlap) {
  // With exactly two crossings, the eight sign checks alone pin the guess (two real
  // crossings, one entering, one leaving, are the two); with four or more, a guess can
  // name two real ones, and only the chain checks refuse it. Both kinds are drawn.
  SplitMix64 rng{4242};
  int pairs = 0, many = 0, accepted = 0;
  long wrong = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const Vec2 far = (trial % 2) ? Vec2{1000.0, -1000.0} : Vec2{};
    const int n = 3 + static_cast<int>(rng.next() % 6), m = 3 + static_cast<int>(rng.next() % 6);
    const Poly a = random_convex(rng, far, n);
    const double ang = rng.range(0, 2 * std::numbers::pi), dist = rng.range(0.0, 2.0);
    const Poly b = random_convex(rng, far + Vec2{dist * std::cos(ang), dist * std::sin(ang)}, m);
    Overlap full;
    if (!intersect_convex(a, b, full)) continue;
    const bench::CrossingGuess truth = bench::find_crossings(a, b);
    if (truth.k1 < 0 && full.crossings < 4) continue;  // containment: no guess to check
    (truth.k1 < 0 ? many : pairs) += 1;
    Overlap o;
    for (int k1 = 0; k1 < m; ++k1)
      for (int i1 = 0; i1 < n; ++i1)
        for (int k2 = 0; k2 < m; ++k2)
          for (int i2 = 0; i2 < n; ++i2) {
            const bench::CrossingGuess g{k1, i1, k2, i2};
            if (g.k1 == truth.k1 && g.i1 == truth.i1 && g.k2 == truth.k2 && g.i2 == truth.i2) continue;
            ++wrong;
            EXPECT_FALSE(bench::overlap_from_guess(a, b, g, o))
                << trial << " (" << full.crossings << " crossings): " << k1 << i1 << k2 << i2;
          }
    EXPECT_FALSE(bench::overlap_from_guess(a, b, bench::CrossingGuess{}, o)) << "a guess out of range";
    if (truth.k1 < 0) continue;
    if (!bench::overlap_from_guess(a, b, truth, o)) {
      // Refused only for a chord below the contact line's length floor.
      EXPECT_LT(norm2(full.chord), kContactLengthFloor * kContactLengthFloor * full.area) << trial;
      continue;
    }
    ++accepted;
    const Poly clip = slow_clip(a, b);
    const double area = polygon_area(clip);
    const Vec2 c = polygon_centroid(clip);
    // The clip sums about the origin, so its own round-off grows with 1000^2 far away.
    const double scale = (trial % 2) ? 1e6 : 1.0;
    EXPECT_NEAR(o.area, area, 1e-12 * scale) << trial;
    EXPECT_NEAR(o.centroid.x, c.x, 1e-12 * scale / area) << trial;
    EXPECT_NEAR(o.centroid.y, c.y, 1e-12 * scale / area) << trial;
    // The contact line joins the two crossing points, which lie on both boundaries.
    EXPECT_NEAR(norm(o.p2 - o.p1), o.length, 1e-12);
    EXPECT_TRUE(inside(a, o.p1, 1e-9) && inside(b, o.p1, 1e-9) && inside(a, o.p2, 1e-9) && inside(b, o.p2, 1e-9));
    EXPECT_NEAR(o.depth, o.area / o.length, 1e-15);
    EXPECT_NEAR(dot(o.normal, o.p2 - o.p1), 0.0, 1e-12);
    EXPECT_GT(dot(o.normal, polygon_centroid(a) - polygon_centroid(b)), 0.0) << "the normal points from b into a";
  }
  EXPECT_GT(pairs, 150);
  EXPECT_GT(many, 50);
  EXPECT_GT(accepted, pairs * 9 / 10);
  EXPECT_GT(wrong, 100000);
}
