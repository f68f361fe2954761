#include "polydem/separation.hpp"

#include <cmath>
#include <cstddef>

namespace polydem {

namespace {

// The largest gap between the vertex sets of p and q along the outward normals of p's
// edges: for each edge, q's least projection on the normal less p's greatest, the
// vertices taken relative to the origin o. p's own vertices are projected too, rather
// than taken to lie behind the edge's line: the rounded world vertices of a polygon with
// a very short edge between nearly flat corners need not be convex to the last ulp, and
// the line of that edge, tilted by their round-off, can cut through p far from the edge.
// A gap between the two sets along any direction is a gap between their convex hulls.
double gap_along_edges(std::span<const Vec2> p, std::span<const Vec2> q, Vec2 o, double best) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 e = p[i + 1 == n ? 0 : i + 1] - p[i];
    const Vec2 out{e.y, -e.x};  // outward normal (not unit)
    // (Compare and select, not std::fmax / std::fmin, which GCC leaves as library calls:
    // the same values, a NaN projection ignored by both. Where they could differ, in the
    // sign of a zero, the gap is a zero either way and is skipped.)
    double hi = -INFINITY, lo = INFINITY;
    for (const Vec2& u : p) {
      const double d = dot(out, u - o);
      hi = d > hi ? d : hi;
    }
    for (const Vec2& v : q) {
      const double d = dot(out, v - o);
      lo = d < lo ? d : lo;
    }
    const double gap = lo - hi;
    if (!(gap > 0.0)) continue;
    const double len = norm(out);
    if (gap > best * len) best = gap / len;
  }
  return best;
}

}  // namespace

double separation_lower_bound(std::span<const Vec2> a, std::span<const Vec2> b) {
  if (a.size() < 3 || b.size() < 3) return 0.0;
  const Vec2 o = a[0];
  return gap_along_edges(b, a, o, gap_along_edges(a, b, o, 0.0));
}

}  // namespace polydem
