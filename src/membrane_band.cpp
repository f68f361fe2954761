#include "membrane_band.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "polydem/predicates.hpp"

namespace polydem::membrane_band {

std::optional<Band> Band::around(std::span<const Vec2> v) {
  if (v.empty()) return std::nullopt;
  // The first vertex reaching the extreme in each of x, y, x + y, x - y, both ways.
  std::array<std::size_t, 8> ext{};
  std::array<double, 8> best;
  best.fill(-std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Vec2 p = v[i];
    const double k[4] = {p.x, p.y, p.x + p.y, p.x - p.y};
    for (int d = 0; d < 4; ++d) {
      if (k[d] > best[2 * d]) best[2 * d] = k[d], ext[2 * d] = i;
      if (-k[d] > best[2 * d + 1]) best[2 * d + 1] = -k[d], ext[2 * d + 1] = i;
    }
  }
  // Their convex hull by the monotone chain, with exact orientations, so that P is convex
  // and counter-clockwise whatever the rounding (collinear corners dropped).
  std::array<Vec2, 8> pts;
  for (int d = 0; d < 8; ++d) pts[d] = v[ext[d]];
  std::sort(pts.begin(), pts.end(), [](Vec2 a, Vec2 b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
  const std::size_t n = static_cast<std::size_t>(std::unique(pts.begin(), pts.end()) - pts.begin());
  if (n < 3) return std::nullopt;
  const std::vector<std::uint32_t> hull = monotone_chain(
      static_cast<std::uint32_t>(n), [&pts](std::uint32_t k) { return pts[k]; }, [](std::uint32_t) { return true; });
  if (hull.size() < 3) return std::nullopt;
  Band b;
  for (std::size_t k = 0; k < hull.size(); ++k) {
    const Vec2 a = pts[hull[k]], t = pts[hull[(k + 1) % hull.size()]] - a;
    b.lines_.push_back({a, perp(t) / norm(t)});  // left of a CCW edge: inside
  }
  // best: max x, -min x, max y, -min y, ...
  b.diagonal_ = std::hypot(best[0] + best[1], best[2] + best[3]);
  b.max_abs_ = std::max({best[0], best[1], best[2], best[3]});
  b.margin = 1e-9 * b.diagonal_;
  return b;
}

double Band::depth(Vec2 p) const {
  double d = std::numeric_limits<double>::infinity();
  for (const Line& l : lines_) d = std::min(d, dot(l.n, p - l.a));
  return d;
}

double Band::depth_holding(std::span<const Vec2> corners) const {
  double least = std::numeric_limits<double>::infinity();
  for (const Line& l : lines_) {
    double far = -std::numeric_limits<double>::infinity();
    for (Vec2 c : corners) far = std::max(far, dot(l.n, c - l.a));
    least = std::min(least, far);
  }
  return least;
}

GrainSizes grain_sizes(std::span<const Vec2> v, std::span<const std::uint32_t> off) {
  GrainSizes s;
  const std::size_t n = off.size() - 1;
  for (std::size_t g = 0; g < n; ++g) {
    Vec2 lo = v[off[g]], hi = lo;
    for (std::uint32_t k = off[g] + 1; k < off[g + 1]; ++k) {
      lo = {std::min(lo.x, v[k].x), std::min(lo.y, v[k].y)};
      hi = {std::max(hi.x, v[k].x), std::max(hi.y, v[k].y)};
    }
    const double diag = norm(hi - lo);
    s.mean += diag;
    s.max = std::max(s.max, diag);
  }
  s.mean /= static_cast<double>(std::max<std::size_t>(n, 1));
  return s;
}

Selection select(const Band& band, std::span<const Vec2> v, std::span<const std::uint32_t> off, double d,
                 double diameter) {
  Selection s;
  const std::size_t n = off.size() - 1;
  for (std::uint32_t g = 0; g < n; ++g) {
    const std::uint32_t b = off[g], e = off[g + 1];
    const double first = band.depth(v[b]);
    bool in = first <= d;
    // Deeper than d + diameter at one vertex: deeper than d at all of them.
    for (std::uint32_t k = b + 1; k < e && !in && first <= d + diameter + band.margin; ++k) in = band.depth(v[k]) <= d;
    if (!in) continue;
    s.vertices.insert(s.vertices.end(), v.begin() + b, v.begin() + e);
    s.offsets.push_back(static_cast<std::uint32_t>(s.vertices.size()));
    s.grains.push_back(g);
  }
  return s;
}

}  // namespace polydem::membrane_band
