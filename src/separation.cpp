#include "polydem/separation.hpp"

#include <cmath>
#include <cstddef>

namespace polydem {

namespace {

// The largest gap along the outward normals of p's edges: for each edge, the least
// signed distance of q's vertices beyond its line (p lies behind every edge line of its
// own: convex, counter-clockwise), the vertices taken relative to the origin o.
double gap_along_edges(std::span<const Vec2> p, std::span<const Vec2> q, Vec2 o, double best) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 pi = p[i] - o;
    const Vec2 e = p[i + 1 == n ? 0 : i + 1] - p[i];
    const Vec2 out{e.y, -e.x};  // outward normal (not unit)
    double least = INFINITY;
    for (const Vec2& v : q) least = std::fmin(least, dot(out, (v - o) - pi));
    if (least <= 0.0) continue;
    const double len = norm(out);
    if (least > best * len) best = least / len;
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
