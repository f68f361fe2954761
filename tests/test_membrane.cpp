// Robustness of build_membrane: closed, simple, CCW, encloses every grain vertex,
// vertices are distinct grain vertices, bending rule, convex-hull limit, notch behaviour.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include "polydem/bend_rule.hpp"
#include "polydem/membrane.hpp"

#include "test_support.hpp"

using namespace polydem;

namespace {

using SplitMix64 = test::SplitMix;  // tests/test_support.hpp

struct Sample {
  std::vector<Vec2> v;
  std::vector<std::uint32_t> off{0};
  std::vector<Vec2> centre;
  void add(const std::vector<Vec2>& poly, Vec2 c) {
    v.insert(v.end(), poly.begin(), poly.end());
    off.push_back(static_cast<std::uint32_t>(v.size()));
    centre.push_back(c);
  }
  std::size_t grains() const { return off.size() - 1; }
};

std::vector<Vec2> random_convex(SplitMix64& rng, Vec2 c, double r) {
  // n jittered angles: consecutive gaps < pi, so c is strictly inside; random radii
  // would break convexity, so all vertices are on the circle of radius r.
  const int n = 3 + static_cast<int>(rng.next() % 6);
  const double step = 2.0 * M_PI / n, phase = rng.uniform(0.0, 2.0 * M_PI);
  std::vector<Vec2> p;
  for (int i = 0; i < n; ++i) {
    const double a = phase + step * (i + rng.uniform(-0.2, 0.2));
    p.push_back(c + r * Vec2(std::cos(a), std::sin(a)));
  }
  return p;
}

// Jittered grid of random convex polygons with gaps; some cells left empty (pores and
// notches, also at the border); optional random "deformation" of every grain.
Sample jittered(std::uint64_t seed, int nx, int ny, double d, Vec2 origin, double hole_fraction, double deform,
                double rmax = 0.5) {
  SplitMix64 rng(seed);
  Sample s;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if (rng.uniform() < hole_fraction) continue;
      const Vec2 c = origin + Vec2((i + 0.5 + rng.uniform(-0.1, 0.1)) * d, (j + 0.5 + rng.uniform(-0.1, 0.1)) * d);
      std::vector<Vec2> p = random_convex(rng, c, rng.uniform(0.3, rmax) * d);
      if (deform > 0.0) {
        const Vec2 shift(rng.uniform(-deform, deform) * d, rng.uniform(-deform, deform) * d);
        const double phi = rng.uniform(-1.0, 1.0);
        for (Vec2& q : p) q = c + shift + rotate(q - c, phi);
        s.add(p, c + shift);
      } else {
        s.add(p, c);
      }
    }
  return s;
}

// Grid of unit squares (touching, shared vertex positions), minus the listed cells.
Sample squares(int nx, int ny, const std::set<std::pair<int, int>>& missing) {
  Sample s;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if (missing.count({i, j})) continue;
      const double x = i, y = j;
      s.add({{x, y}, {x + 1, y}, {x + 1, y + 1}, {x, y + 1}}, {x + 0.5, y + 0.5});
    }
  return s;
}

int sgn(double v) { return (v > 0) - (v < 0); }
bool seg_intersect(Vec2 p1, Vec2 p2, Vec2 q1, Vec2 q2) {
  const int o1 = sgn(cross(p2 - p1, q1 - p1)), o2 = sgn(cross(p2 - p1, q2 - p1));
  const int o3 = sgn(cross(q2 - q1, p1 - q1)), o4 = sgn(cross(q2 - q1, p2 - q1));
  if (o1 == 0 && o2 == 0) {
    auto on = [](Vec2 a, Vec2 b, Vec2 c) {
      return std::min(a.x, b.x) <= c.x && c.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= c.y &&
             c.y <= std::max(a.y, b.y);
    };
    return on(p1, p2, q1) || on(p1, p2, q2) || on(q1, q2, p1) || on(q1, q2, p2);
  }
  return o1 * o2 <= 0 && o3 * o4 <= 0;
}

double seg_dist(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double t = std::clamp(dot(p - a, ab) / dot(ab, ab), 0.0, 1.0);
  return norm(p - (a + t * ab));
}

// Inside (crossing number) or within tol of the boundary.
bool inside_or_on(const std::vector<Vec2>& poly, Vec2 p, double tol) {
  const std::size_t n = poly.size();
  bool in = false;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 a = poly[j], b = poly[i];
    if (seg_dist(p, a, b) <= tol) return true;
    if ((b.y > p.y) != (a.y > p.y)) {
      const double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x) in = !in;
    }
  }
  return in;
}

double area(const std::vector<Vec2>& p) {
  double s = 0;
  for (std::size_t i = 0; i < p.size(); ++i) s += cross(p[i], p[(i + 1) % p.size()]);
  return 0.5 * s;
}

// Independent convex hull (gift wrapping), strictly convex vertices, CCW.
std::vector<Vec2> gift_wrap(const std::vector<Vec2>& pts) {
  std::size_t start = 0;
  for (std::size_t i = 1; i < pts.size(); ++i)
    if (pts[i].x < pts[start].x || (pts[i].x == pts[start].x && pts[i].y < pts[start].y)) start = i;
  std::vector<Vec2> h;
  std::size_t cur = start;
  do {
    h.push_back(pts[cur]);
    std::size_t nxt = cur == 0 ? 1 : 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (pts[i] == pts[cur]) continue;
      const double c = cross(pts[nxt] - pts[cur], pts[i] - pts[cur]);
      if (c < 0 || (c == 0 && norm2(pts[i] - pts[cur]) > norm2(pts[nxt] - pts[cur]))) nxt = i;
    }
    cur = nxt;
  } while (!(pts[cur] == pts[start]) && h.size() <= pts.size());
  return h;
}

// Drop vertices where the polygon does not turn (collinear).
std::vector<Vec2> strictly_convex_part(const std::vector<Vec2>& p) {
  std::vector<Vec2> out;
  const std::size_t n = p.size();
  for (std::size_t k = 0; k < n; ++k)
    if (cross(p[k] - p[(k + n - 1) % n], p[(k + 1) % n] - p[k]) != 0.0) out.push_back(p[k]);
  return out;
}

void check_membrane(const Sample& s, double theta, double scale, bool no_overlaps = false) {
  SCOPED_TRACE(::testing::Message() << "theta=" << theta << " grains=" << s.grains());
  const Membrane m = build_membrane(s.v, s.off, {theta});
  const std::vector<Vec2> p = membrane_positions(m, s.v, s.off);
  const std::size_t n = p.size();
  ASSERT_GE(n, 3u);
  // vertices are grain vertices, distinct as grain vertices and as positions
  std::set<std::pair<std::uint32_t, std::uint32_t>> ids;
  std::set<std::pair<double, double>> where;
  for (const MembraneVertex& v : m.vertices) {
    ASSERT_LT(v.grain, s.grains());
    ASSERT_LT(v.vertex, s.off[v.grain + 1] - s.off[v.grain]);
    EXPECT_TRUE(ids.insert({v.grain, v.vertex}).second);
  }
  for (const Vec2& q : p) EXPECT_TRUE(where.insert({q.x, q.y}).second);
  // CCW
  EXPECT_GT(area(p), 0.0);
  EXPECT_NEAR(membrane_area(p), area(p), 1e-9 * std::abs(area(p)));
  // simple: non-adjacent segments never meet; adjacent ones only at the shared vertex
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const bool adjacent = (j == i + 1) || (i == 0 && j == n - 1);
      const Vec2 a = p[i], b = p[(i + 1) % n], c = p[j], d = p[(j + 1) % n];
      if (!adjacent) {
        ASSERT_FALSE(seg_intersect(a, b, c, d)) << "segments " << i << " and " << j << " intersect";
      } else {
        // shared vertex; they must not fold back onto each other
        const Vec2 sh = (j == i + 1) ? b : a;
        const Vec2 o1 = (j == i + 1) ? a : b, o2 = (j == i + 1) ? d : c;
        const Vec2 u = o1 - sh, w = o2 - sh;
        ASSERT_FALSE(cross(u, w) == 0.0 && dot(u, w) > 0.0) << "segments " << i << " and " << j << " overlap";
      }
    }
  // every grain vertex inside or on the membrane
  for (const Vec2& q : s.v) ASSERT_TRUE(inside_or_on(p, q, 1e-9 * scale)) << q.x << " " << q.y;
  // grain centres strictly inside
  for (const Vec2& c : s.centre) ASSERT_TRUE(inside_or_on(p, c, 0.0));
  // without overlaps the grain interiors are inside too: points just inside every grain
  // near each vertex and each edge midpoint
  if (no_overlaps)
    for (std::size_t g = 0; g < s.grains(); ++g)
      for (std::uint32_t k = s.off[g]; k < s.off[g + 1]; ++k) {
        const Vec2 a = s.v[k], b = s.v[k + 1 == s.off[g + 1] ? s.off[g] : k + 1], c = s.centre[g];
        ASSERT_TRUE(inside_or_on(p, a + 1e-6 * (c - a), 0.0)) << "grain " << g << " cut near a vertex";
        const Vec2 m = 0.5 * (a + b);
        ASSERT_TRUE(inside_or_on(p, m + 1e-6 * (c - m), 0.0)) << "grain " << g << " cut near an edge";
      }
  // bending rule at re-entrant vertices
  for (std::size_t k = 0; k < n; ++k) EXPECT_GE(bending_angle(p, k), -theta - 1e-12);
  // deterministic
  const Membrane m2 = build_membrane(s.v, s.off, {theta});
  EXPECT_EQ(m.vertices, m2.vertices);
}

}  // namespace

TEST(Membrane, RandomPackingsAreClosedSimpleCcwAndEnclosing) {
  const double thetas[] = {1e-9, 0.2, M_PI / 4, M_PI / 2, 2.5};
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    const double d = (seed % 3 == 0) ? 1e-3 : 1.0;
    const Vec2 origin = (seed % 2 == 0) ? Vec2(0, 0) : Vec2(-37.0 * d, 120.0 * d);
    const int nx = 3 + static_cast<int>(seed % 7), ny = 2 + static_cast<int>((seed * 5) % 9);
    const double holes = (seed % 4) * 0.1;
    for (double deform : {0.0, 0.15, 0.4}) {
      const Sample s = jittered(seed, nx, ny, d, origin, holes, deform);
      if (s.grains() == 0) continue;
      for (double th : thetas) check_membrane(s, th, d, true);
    }
    // radius <= 0.38 d with centre jitter 0.1 d: no two grains overlap, so the membrane
    // must not cut into any grain
    const Sample sep = jittered(seed + 1000, nx, ny, d, origin, holes, 0.0, 0.38);
    if (sep.grains() == 0) continue;
    for (double th : thetas) check_membrane(sep, th, d, true);
  }
}

TEST(Membrane, LargeThresholdOnHeavilyOverlappingPackings) {
  // theta > pi/2: the admissible lens over an edge reaches past its end points (a
  // search limited to the edge's span cut off vertices), and the turn at an edge end
  // can exceed pi (a fold that atan2 reports as a small re-entrant angle).
  for (std::uint64_t seed = 200; seed < 400; ++seed) {
    const Sample s = jittered(seed, 3 + seed % 7, 2 + (seed * 5) % 9, 1.0, Vec2(-37.0, 120.0), 0.1, 0.4);
    if (s.grains() == 0) continue;
    for (double th : {2.0, 2.5, 3.0}) check_membrane(s, th, 1.0);
  }
}

TEST(Membrane, RegressionGrainCrossingTheCutTriangleAsABand) {
  // A small grain crossed the thin removed triangle as a band (all its vertices outside
  // the triangle, its edges crossing both new membrane edges): it was cut.
  for (std::uint64_t seed : {520u, 557u}) {
    const Sample s = jittered(seed, 3 + seed % 7, 2 + (seed * 5) % 9, 1.0, seed % 2 ? Vec2(-37.0, 120.0) : Vec2(0, 0),
                              (seed % 4) * 0.1, 0.4);
    check_membrane(s, 2.5, 1.0, true);
  }
}

TEST(Membrane, LargerDeformedPackingWithOverlaps) {
  // 40 x 40 cells, 10% holes, grains shifted and rotated (neighbours overlap).
  const Sample s = jittered(2024, 40, 40, 0.01, {5.0, 5.0}, 0.1, 0.15);
  for (double th : {M_PI / 4, M_PI / 2, 3.0}) check_membrane(s, th, 0.01, true);
}

TEST(Membrane, BrickWallAndHoneycombWithExactContacts) {
  // Bricks 2x1 with rows offset by 1: vertices lie exactly on neighbours' edges
  // (T-junctions); some bricks missing at the border. Hexagons share vertices exactly.
  Sample bricks;
  for (int j = 0; j < 7; ++j)
    for (int i = 0; i < 6; ++i) {
      if ((i * 7 + j * 3) % 11 == 0) continue;
      const double x = 2.0 * i + (j % 2), y = j;
      bricks.add({{x, y}, {x + 2, y}, {x + 2, y + 1}, {x, y + 1}}, {x + 1, y + 0.5});
    }
  Sample hex;
  const double r = 1.0, hgt = std::sqrt(3.0) * r;
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 6; ++i) {
      if ((i + 2 * j) % 7 == 3) continue;
      const Vec2 c(1.5 * r * i, hgt * (j + 0.5 * (i % 2)));
      std::vector<Vec2> p;
      for (int k = 0; k < 6; ++k) p.push_back(c + r * Vec2(std::cos(k * M_PI / 3), std::sin(k * M_PI / 3)));
      hex.add(p, c);
    }
  for (double th : {1e-9, 0.5, M_PI / 4, M_PI / 2, 2.0, 3.0}) {
    check_membrane(bricks, th, 1.0, true);
    check_membrane(hex, th, 1.0, true);
  }
}

TEST(Membrane, SingleGrainIsItsOwnMembrane) {
  Sample s;
  s.add({{0, 0}, {2, 0}, {3, 1}, {1, 2}}, {1.5, 0.75});
  const Membrane m = build_membrane(s.v, s.off, {});
  EXPECT_EQ(membrane_positions(m, s.v, s.off), (std::vector<Vec2>{{0, 0}, {2, 0}, {3, 1}, {1, 2}}));
}

TEST(Membrane, TinyThresholdGivesConvexHull) {
  for (std::uint64_t seed = 100; seed < 120; ++seed) {
    const Sample s = jittered(seed, 6, 5, 1.0, {3.0, -2.0}, 0.2, 0.1);
    if (s.grains() < 2) continue;
    const std::vector<Vec2> p = membrane_positions(build_membrane(s.v, s.off, {1e-9}), s.v, s.off);
    const std::vector<Vec2> hull = gift_wrap(s.v);
    const std::vector<Vec2> mem = strictly_convex_part(p);
    ASSERT_EQ(mem.size(), hull.size());
    // same cyclic sequence
    const auto it = std::find(mem.begin(), mem.end(), hull[0]);
    ASSERT_NE(it, mem.end());
    const std::size_t off = static_cast<std::size_t>(it - mem.begin());
    for (std::size_t k = 0; k < hull.size(); ++k) EXPECT_EQ(mem[(off + k) % mem.size()], hull[k]);
  }
}

TEST(Membrane, NotchFollowedAtHalfPiBridgedAtQuarterPi) {
  // 6x6 unit squares; cells (5,2) and (5,3) removed: a notch 1 deep and 2 wide in the
  // right side. At a notch corner the contour bends by pi/2.
  const Sample s = squares(6, 6, {{5, 2}, {5, 3}});
  check_membrane(s, M_PI / 4, 1.0, true);
  check_membrane(s, M_PI / 2, 1.0, true);
  const auto quarter = membrane_positions(build_membrane(s.v, s.off, {M_PI / 4}), s.v, s.off);
  const auto half = membrane_positions(build_membrane(s.v, s.off, {M_PI / 2}), s.v, s.off);
  EXPECT_DOUBLE_EQ(area(quarter), 36.0);  // bridged: the outer square
  EXPECT_DOUBLE_EQ(area(half), 34.0);     // follows the notch
  for (Vec2 q : {Vec2(5, 2), Vec2(5, 3), Vec2(5, 4)})
    EXPECT_NE(std::find(half.begin(), half.end(), q), half.end());
  EXPECT_EQ(std::find(quarter.begin(), quarter.end(), Vec2(5, 3)), quarter.end());
  // A shallow notch (width 4, depth 1): bridging vertex (7,4) bends by 2 atan(1/2) =
  // 0.9273 rad, so the notch is entered at theta = 0.93 but bridged at pi/4.
  const Sample w = squares(8, 8, {{7, 2}, {7, 3}, {7, 4}, {7, 5}});
  check_membrane(w, M_PI / 4, 1.0, true);
  check_membrane(w, 0.93, 1.0, true);
  EXPECT_DOUBLE_EQ(area(membrane_positions(build_membrane(w.v, w.off, {M_PI / 4}), w.v, w.off)), 64.0);
  EXPECT_LT(area(membrane_positions(build_membrane(w.v, w.off, {0.93}), w.v, w.off)), 64.0);
}

TEST(Membrane, FullSquareGridIsTheOuterSquare) {
  const Sample s = squares(5, 4, {});
  for (double th : {1e-9, M_PI / 4, M_PI / 2, 3.0}) {
    check_membrane(s, th, 1.0, true);
    const auto p = membrane_positions(build_membrane(s.v, s.off, {th}), s.v, s.off);
    EXPECT_DOUBLE_EQ(area(p), 20.0);
    EXPECT_EQ(p.size(), 18u);  // every boundary grid point, collinear ones included
  }
}

TEST(Membrane, LargeThresholdFollowsPoresBetterThanSmall) {
  const Sample s = jittered(7, 12, 12, 1.0, {0, 0}, 0.25, 0.1);
  double prev = 1e300;
  for (double th : {1e-9, M_PI / 8, M_PI / 4, M_PI / 2, 2.5}) {
    const double a = membrane_area(build_membrane(s.v, s.off, {th}), s.v, s.off);
    EXPECT_LE(a, prev * (1 + 1e-12));
    prev = a;
  }
}

// The builder's result is a function of the input alone, not of its grid: its
// orientation tests are exact (src/predicates.cpp). With rounded ones, the five nearly
// collinear triangles below (found in review, docs/membrane.md) gave two different
// membranes for two cell sizes: a rounded orientation of 0 let segments 9 units apart
// "intersect", and a point far outside a flat grain's box came out inside it.
TEST(Membrane, ResultDoesNotDependOnGridCells) {
  Sample flat;
  flat.add({{7.056712265110817, 1.2460761946143719}, {7.9567122651108173, 1.4049984424007245},
            {7.5067122651108171, 1.3255373185075483}}, {});
  flat.add({{11.449999999999999, 2.0218441523930415}, {11.9, 2.1013052762862179}, {11, 1.9423830284998651}}, {});
  flat.add({{22.060718560590846, 3.8954877571457849}, {22.960718560590845, 4.0544100049321372},
            {22.510718560590846, 3.9749488810389613}}, {});
  flat.add({{27, 4.767667433590578}, {27.899999999999999, 4.9265896813769308}, {27.449999999999999, 4.8471285574837539}},
           {});
  flat.add({{35, 6.1803096361359344}, {35.899999999999999, 6.3392318839222872}, {35.450000000000003, 6.2597707600291104}},
           {});
  std::vector<Sample> samples{flat};
  for (std::uint64_t seed : {3u, 8u, 21u}) samples.push_back(jittered(seed, 9, 7, 1.0, {-37.0, 120.0}, 0.2, 0.4));
  samples.push_back(jittered(2024, 30, 30, 0.01, {5.0, 5.0}, 0.1, 0.15));
  for (std::size_t k = 0; k < samples.size(); ++k)
    for (double th : {M_PI / 8, M_PI / 4, M_PI / 2, 2.5}) {
      const Membrane ref = build_membrane(samples[k].v, samples[k].off, {th, 1.0});
      for (double scale : {0.25, 0.5, 0.75, 1.5, 2.0, 4.0, 16.0}) {
        const Membrane m = build_membrane(samples[k].v, samples[k].off, {th, scale});
        EXPECT_EQ(m.vertices, ref.vertices) << "sample " << k << " theta " << th << " cell_scale " << scale;
      }
    }
}

// The build from the boundary band (docs/membrane.md, "The boundary band") must give the
// membrane of the whole input, bit for bit: on packings large enough for the band to be
// tried, at every threshold, with pores, notches at the border, overlaps, offsets and
// scales. The band must also have been used (grains_built below the total), or the
// comparison would show nothing.
TEST(Membrane, BoundaryBandBuildIsTheWholeInputsBuild) {
  struct Case {
    std::uint64_t seed;
    int nx, ny;
    double d;
    Vec2 origin;
    double holes, deform;
  };
  const Case cases[] = {{1, 30, 30, 1.0, {0, 0}, 0.0, 0.0},
                        {2, 40, 25, 1e-3, {-0.037, 0.12}, 0.1, 0.15},
                        {3, 25, 60, 1.0, {-37.0, 120.0}, 0.3, 0.4},
                        {4, 50, 50, 0.01, {5.0, 5.0}, 0.05, 0.15},
                        {5, 70, 20, 1.0, {1e4, -3e4}, 0.2, 0.0}};
  int used = 0, tried = 0;
  for (const Case& c : cases) {
    const Sample s = jittered(c.seed, c.nx, c.ny, c.d, c.origin, c.holes, c.deform);
    for (double th : {1e-9, M_PI / 8, M_PI / 4, M_PI / 2, 2.5}) {
      SCOPED_TRACE(::testing::Message() << "seed " << c.seed << " theta " << th);
      MembraneOptions all{th};
      all.boundary_band = false;
      MembraneBuildInfo info;
      const Membrane m = build_membrane(s.v, s.off, {th}, &info);
      EXPECT_EQ(m.vertices, build_membrane(s.v, s.off, all).vertices);
      ++tried;
      used += info.band_attempts > 0 && info.grains_built < s.grains();
    }
  }
  // (Some inputs, at the larger thresholds, need a band too deep to pay: built whole.)
  EXPECT_GE(2 * used, tried) << "the band was seldom used: the comparison shows little";
}

// Random inputs for the band-against-whole comparison, built to reach every part of the
// band's proof: grids of squares (positions shared by up to four grains) with holes and
// slots cut in from the border (pockets many cells deep), or jittered convex polygons
// that overlap; thresholds up to 3.1 (the lens reaching past the edge's ends), edges
// that find no candidate, elongated samples, scales from 1e-3 to 1e3 and offsets up to
// 50 sample sizes.
Sample band_case(std::uint64_t seed, double& theta) {
  SplitMix64 rng(seed);
  const bool strip = rng.uniform() < 0.2;
  const int nx = strip ? 100 + static_cast<int>(rng.next() % 200) : 16 + static_cast<int>(rng.next() % 30);
  const int ny = strip ? 3 + static_cast<int>(rng.next() % 3) : 16 + static_cast<int>(rng.next() % 30);
  const double d = std::pow(10.0, 3.0 * static_cast<double>(rng.next() % 3) - 3.0);
  const Vec2 origin = rng.uniform(-50.0, 50.0) * d * nx * Vec2(1.0, rng.uniform(-1.0, 1.0));
  theta = rng.uniform() < 0.3 ? rng.uniform(2.9, 3.1) : rng.uniform(0.0, 3.0);
  if (rng.uniform() < 0.5)
    return jittered(rng.next(), nx, ny, d, origin, rng.uniform(0.0, 0.3), rng.uniform(0.0, 0.4), rng.uniform(0.4, 0.9));
  std::set<std::pair<int, int>> missing;
  const double holes = rng.uniform(0.0, 0.15);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if (rng.uniform() < holes) missing.insert({i, j});
  for (int k = static_cast<int>(rng.next() % 4); k-- > 0;) {  // slots from the left or the bottom
    const bool left = rng.next() % 2;
    const int width = 1 + static_cast<int>(rng.next() % 4), depth = 1 + static_cast<int>(rng.next() % (left ? nx : ny));
    const int at = static_cast<int>(rng.next() % static_cast<std::uint64_t>(left ? ny : nx));
    for (int a = 0; a < depth; ++a)
      for (int b = at; b < at + width; ++b) missing.insert(left ? std::pair{a, b} : std::pair{b, a});
  }
  Sample s = squares(nx, ny, missing);
  for (Vec2& v : s.v) v = origin + d * v;
  return s;
}

// The band's build against the whole input's on many random inputs (band_case): the same
// membrane, bit for bit. Fails when the band's check leaves out the lens's reach past the
// edge's ends, checks less height than the search looked at, or skips the check when no
// candidate was found.
TEST(Membrane, BoundaryBandBuildIsTheWholeInputsBuildOnRandomInputs) {
  int used = 0, cases = 0;
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    double theta = 0.0;
    const Sample s = band_case(seed, theta);
    if (s.grains() < 256) continue;
    MembraneOptions all{theta};
    all.boundary_band = false;
    MembraneBuildInfo info;
    const Membrane m = build_membrane(s.v, s.off, {theta}, &info);
    ASSERT_EQ(m.vertices, build_membrane(s.v, s.off, all).vertices) << "seed " << seed << " theta " << theta;
    ++cases;
    used += info.grains_built < s.grains();
  }
  EXPECT_GE(cases, 300);
  // (Thresholds near pi dig deep, and the build is then from every grain.)
  EXPECT_GE(3 * used, cases) << "the band was seldom used: the comparison shows little";
}

// Where the membrane follows a channel deep into the sample, a band one grain deep
// does not hold the queries: the build must notice, and deepen the band or build from
// every grain. A slot 4 cells wide and 26 deep into a 40 x 40 grid of unit squares at
// theta_th = 2: the membrane goes down to the slot's floor. Fails when the builder does
// not check that its queries stayed in the band (it then returns the band's membrane,
// which bridges the slot).
TEST(Membrane, BoundaryBandDeepensWhereTheMembraneGoesDeep) {
  std::set<std::pair<int, int>> slot;
  for (int i = 0; i < 26; ++i)
    for (int j = 18; j < 22; ++j) slot.insert({i, j});
  const Sample s = squares(40, 40, slot);
  MembraneOptions all{2.0};
  all.boundary_band = false;
  const Membrane whole = build_membrane(s.v, s.off, all);
  MembraneBuildInfo info;
  const Membrane m = build_membrane(s.v, s.off, {2.0}, &info);
  EXPECT_EQ(m.vertices, whole.vertices);
  EXPECT_GE(info.band_attempts, 1);
  const std::vector<Vec2> p = membrane_positions(m, s.v, s.off);
  EXPECT_TRUE(std::any_of(p.begin(), p.end(), [](Vec2 q) { return q.x == 26.0 && q.y == 20.0; }));
  EXPECT_DOUBLE_EQ(area(p), 40.0 * 40.0 - 4.0 * 26.0);  // every square, and no more
}

// Far from the origin against the sample's size the rounding of the coordinates could
// approach the band's margins (docs/membrane.md, "The boundary band", step 3): the band
// is not used there, and the build is the whole input's.
TEST(Membrane, BoundaryBandIsNotUsedFarFromTheOriginAgainstTheSample) {
  for (double offset : {1e3, 1e7}) {
    const Sample s = jittered(11, 30, 30, 1.0, {offset, -offset}, 0.1, 0.15);
    MembraneOptions all{M_PI / 4};
    all.boundary_band = false;
    MembraneBuildInfo info;
    EXPECT_EQ(build_membrane(s.v, s.off, {M_PI / 4}, &info).vertices, build_membrane(s.v, s.off, all).vertices);
    // The sample's diagonal is ~42: 1e3 is ~24 diagonals away (used), 1e7 over 1e3 (not).
    EXPECT_EQ(info.band_attempts > 0, offset < 1e4) << offset;
  }
}

// Grains without size (all vertices of each at one point) give the band no depth to
// start from: the build must still end, from every grain.
TEST(Membrane, BoundaryBandOfGrainsWithoutSizeBuildsFromEveryGrain) {
  Sample s;
  for (int j = 0; j < 20; ++j)
    for (int i = 0; i < 20; ++i) s.add(std::vector<Vec2>(3, Vec2(i, j + 0.01 * i)), {});
  MembraneBuildInfo info;
  const Membrane m = build_membrane(s.v, s.off, {M_PI / 4}, &info);
  EXPECT_EQ(info.grains_built, s.grains());
  EXPECT_GE(m.vertices.size(), 3u);
}

// The refinement's bending rule decides most candidates without the atan2 (BendRule): its
// verdict must be the atan2's on every input, in particular at ratios s / d within a few
// ulps of tan(theta) and at the edges of the quick test's margin, for thresholds inside
// and outside the quick test's range, and at zeros of either sign.
TEST(Membrane, BendRuleGivesTheAtan2sVerdict) {
  SplitMix64 rng(20261215);
  std::size_t checked = 0;
  for (const double theta :
       {0.0, 5e-4, 1e-3, 0.01, 0.3, M_PI / 8, M_PI / 4, 1.0, 1.4, 1.5, 1.5000001, M_PI / 2, 2.0, 3.0}) {
    const BendRule rule(theta);
    const auto check = [&](double s, double d) {
      if (!(s >= 0.0)) return;  // the rule's domain: s = max(0, ...) >= +0
      ++checked;
      ASSERT_EQ(rule.admits(s, d), std::atan2(s, d) <= theta) << "theta " << theta << " s " << s << " d " << d;
    };
    for (const double s0 : {0.0, 1.0})
      for (const double d0 : {0.0, -0.0, 1.0, -1.0}) check(s0, d0);
    const double t = std::tan(theta);
    for (int k = 0; k < 20000; ++k) {
      const double d = std::ldexp(rng.uniform(1.0, 2.0), static_cast<int>(rng.next() % 40) - 20);
      const double sd = (rng.next() & 1) ? d : -d;
      check(rng.uniform(0.0, 4.0) * d, sd);  // anywhere
      // On the line s = d tan(theta): within a few ulps, and at the quick test's margins.
      const double on = d * t;
      double s = on;
      const int ulps = static_cast<int>(rng.next() % 9);
      for (int u = 0; u < ulps; ++u) s = std::nextafter(s, (k & 1) ? 0.0 : 2.0 * on + 1.0);
      check(s, d);
      for (const double e : {1e-8, -1e-8, 1.0001e-8, -1.0001e-8, 0.9999e-8, -0.9999e-8, 1e-7, -1e-7})
        check(on * (1.0 + e), d);
    }
  }
  EXPECT_GT(checked, 2000000u);  // (those with tan(theta) < 0 drop out of the line's)
}

TEST(Membrane, RejectsBadInput) {
  Sample s;
  s.add({{0, 0}, {1, 0}, {0, 1}}, {0.3, 0.3});
  EXPECT_THROW(build_membrane(s.v, s.off, {-0.1}), std::invalid_argument);
  EXPECT_THROW(build_membrane(s.v, s.off, {M_PI}), std::invalid_argument);
  EXPECT_THROW(build_membrane(s.v, s.off, {M_PI / 4, 0.2}), std::invalid_argument);
  EXPECT_THROW(build_membrane(s.v, s.off, {M_PI / 4, 17.0}), std::invalid_argument);
  EXPECT_THROW(build_membrane(s.v, s.off, {M_PI / 4, std::nan("")}), std::invalid_argument);
  const std::vector<std::uint32_t> bad{0, 2};
  EXPECT_THROW(build_membrane(s.v, bad, {}), std::invalid_argument);
  // Degenerate extents: every vertex at one point, or all on one vertical line (zero
  // width: the grids must still be well defined; the sanitizer build checks that).
  const std::vector<Vec2> point(3, Vec2{1.0, 1.0});
  const std::vector<std::uint32_t> one{0, 3};
  EXPECT_THROW(build_membrane(point, one, {}), std::invalid_argument);
  const std::vector<Vec2> line{{2.0, 0.0}, {2.0, 1.0}, {2.0, 3.0}};
  EXPECT_THROW(build_membrane(line, one, {}), std::invalid_argument);
}
