#pragma once
// A measured design option, not the library's kernel (docs/performance.md, "A walk from
// the last step's crossings"): the overlap of two convex polygons from a guess of their
// two crossing edges, as a temporally coherent narrowphase would take it from the
// previous step. It answers one question with a number: what a pair costs when the
// crossings are known in advance and only checked, against the eight-lane kernel that
// forms both side matrices whole (BM_OverlapWalk against BM_OverlapPolydemBatch).
//
// The certificate (exact arithmetic). Let b enter a at P1 on b's edge k1 through a's edge
// i1, and leave it at P2 on b's edge k2 through a's edge i2. If each of those two edge
// pairs crosses properly (strict signs of the four side values), and every vertex of b's
// chain k1+1..k2 and of a's chain i2+1..i1 is strictly inside the other polygon, then the
// closed curve C = P1, b's chain, P2, a's chain is the boundary of a ∩ b: C lies in a ∩ b
// (its vertices do, and both polygons are convex), each point of C is on the boundary of
// a or of b and so on the boundary of a ∩ b, and a Jordan curve inside another Jordan
// curve is that curve. So no other crossing exists and nothing else needs a test. In
// floating point the signs would need margins (and a rule for what a failed margin
// does): that, and the guess becoming part of the state, is why this is a change of the
// kernel's rule book and not a drop-in (docs/performance.md).
#include <cmath>
#include <span>

#include "polydem/overlap.hpp"
#include "polydem/vec2.hpp"

namespace polydem::bench {

/// The two crossings of b's boundary with a's: b's edge k1 enters a through a's edge i1,
/// b's edge k2 leaves it through a's edge i2 (edge e joins vertex e to e + 1).
struct CrossingGuess {
  int k1 = -1, i1 = -1, k2 = -1, i2 = -1;
};

/// cross(E_e(p), v - p_e): > 0 when v is strictly inside edge line e of the CCW polygon p.
inline double side_of(std::span<const Vec2> p, int e, Vec2 v) {
  const int f = (e + 1 == static_cast<int>(p.size())) ? 0 : e + 1;
  return cross(p[f] - p[e], v - p[e]);
}

/// x and y nonzero and of opposite signs: the two ends of a segment strictly on the two
/// sides of a line.
inline bool strictly_opposite(double x, double y) { return (x < 0.0 && y > 0.0) || (x > 0.0 && y < 0.0); }

/// Every crossing of the boundaries by brute force (every edge pair, strict signs): the
/// guess when there are exactly two, else {-1, ...}. For the benchmark's set-up.
inline CrossingGuess find_crossings(std::span<const Vec2> a, std::span<const Vec2> b) {
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  CrossingGuess g;
  int count = 0;
  for (int k = 0; k < m; ++k)
    for (int i = 0; i < n; ++i) {
      const double s0 = side_of(a, i, b[k]), s1 = side_of(a, i, b[(k + 1) % m]);
      const double t0 = side_of(b, k, a[i]), t1 = side_of(b, k, a[(i + 1) % n]);
      if (!strictly_opposite(s0, s1) || !strictly_opposite(t0, t1)) continue;
      ++count;
      if (s0 < 0.0) {
        g.k1 = k;
        g.i1 = i;
      } else {
        g.k2 = k;
        g.i2 = i;
      }
    }
  return count == 2 && g.k1 >= 0 && g.k2 >= 0 ? g : CrossingGuess{};
}

/// The overlap from the guess g, checked by the certificate above. Returns false when a
/// check fails (the guess is stale or out of range: the caller would run the full
/// kernel). Fills area, centroid, chord, p1, p2, normal, length and depth like
/// intersect_convex's two-crossing case, for chords above the length floor (a shorter one
/// is left to the full kernel). Unlike the kernel it has no touching threshold (an area
/// below 1e-13 of the size squared counts as apart there): the benchmark's pairs are far
/// above it.
inline bool overlap_from_guess(std::span<const Vec2> a, std::span<const Vec2> b, const CrossingGuess& g, Overlap& out) {
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  if (g.k1 < 0 || g.k1 >= m || g.k2 < 0 || g.k2 >= m || g.i1 < 0 || g.i1 >= n || g.i2 < 0 || g.i2 >= n) return false;
  const int k1n = (g.k1 + 1 == m) ? 0 : g.k1 + 1, k2n = (g.k2 + 1 == m) ? 0 : g.k2 + 1;
  const int i1n = (g.i1 + 1 == n) ? 0 : g.i1 + 1, i2n = (g.i2 + 1 == n) ? 0 : g.i2 + 1;
  // The two crossings: b's edge against a's edge line, a's edge against b's edge line.
  // (Differences of nearby coordinates are exact, so these need no shifted origin.)
  const double e0 = side_of(a, g.i1, b[g.k1]), e1 = side_of(a, g.i1, b[k1n]);
  const double f0 = side_of(b, g.k1, a[g.i1]), f1 = side_of(b, g.k1, a[i1n]);
  const double l0 = side_of(a, g.i2, b[g.k2]), l1 = side_of(a, g.i2, b[k2n]);
  const double h0 = side_of(b, g.k2, a[g.i2]), h1 = side_of(b, g.k2, a[i2n]);
  if (!(e0 < 0.0 && e1 > 0.0) || !(l0 > 0.0 && l1 < 0.0)) return false;
  if (!strictly_opposite(f0, f1) || !strictly_opposite(h0, h1)) return false;
  const double t1 = e0 / (e0 - e1), t2 = l0 / (l0 - l1);
  // The crossing points relative to o = b's vertex k1, so that they carry the round-off of
  // the grains' size, not of their distance from the origin (the kernel shifts its
  // coordinates for the same reason).
  const Vec2 o = b[g.k1];
  const Vec2 p1 = t1 * (b[k1n] - o), p2 = (b[g.k2] - o) + t2 * (b[k2n] - b[g.k2]);
  if (g.k1 == g.k2 && !(t1 < t2)) return false;  // one edge of b enters and leaves: in that order
  if (g.i1 == g.i2) {
    // One edge of a carries both crossings: P2 before P1 along it.
    if (!(dot(p2 - p1, a[i1n] - a[g.i1]) < 0.0)) return false;
  }
  // Green sums over P1, b's chain, P2, a's chain, about P1 (a point of the overlap: the
  // centroid's round-off then scales with the overlap's size); each chain vertex checked.
  // (k1 == k2 leaves b's chain empty, i1 == i2 a's.)
  double a2 = 0.0, cx = 0.0, cy = 0.0;
  Vec2 u{};
  const auto add = [&](Vec2 v) __attribute__((always_inline)) {
    const double c = cross(u, v);
    a2 += c;
    cx += (u.x + v.x) * c;
    cy += (u.y + v.y) * c;
    u = v;
  };
  for (int k = k1n; k != k2n; k = (k + 1 == m) ? 0 : k + 1) {
    for (int i = 0; i < n; ++i)
      if (!(side_of(a, i, b[k]) > 0.0)) return false;
    add((b[k] - o) - p1);
  }
  add(p2 - p1);
  for (int i = i2n; i != i1n; i = (i + 1 == n) ? 0 : i + 1) {
    for (int k = 0; k < m; ++k)
      if (!(side_of(b, k, a[i]) > 0.0)) return false;
    add((a[i] - o) - p1);
  }
  add(Vec2{});
  const double area = 0.5 * a2;
  if (!(area > 0.0)) return false;
  const Vec2 s = p2 - p1;
  const double s2 = norm2(s);
  if (!(s2 >= kContactLengthFloor * kContactLengthFloor * area)) return false;
  out.area = area;
  out.centroid = o + (p1 + Vec2{cx, cy} / (3.0 * a2));
  out.crossings = 2;
  out.chord = s;
  out.length = std::sqrt(s2);
  const double inv = 1.0 / out.length;
  out.normal = Vec2{s.y, -s.x} * inv;
  out.depth = area * inv;
  out.p1 = o + p1;
  out.p2 = o + p2;
  return true;
}

}  // namespace polydem::bench
