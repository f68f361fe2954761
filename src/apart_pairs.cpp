#include "polydem/apart_pairs.hpp"

#include <algorithm>
#include <cmath>

#include "polydem/separation.hpp"

namespace polydem {

namespace {
bool g_leave_out = true;  // detail::set_leave_out_apart_pairs
}  // namespace

namespace detail {
void set_leave_out_apart_pairs(bool on) { g_leave_out = on; }
bool leave_out_apart_pairs() { return g_leave_out; }
}  // namespace detail

void ApartPairs::reset_motions() { std::fill(motion_.begin(), motion_.end(), 0.0f); }

void ApartPairs::begin_step(std::size_t pairs, std::uint64_t revision, std::uint64_t build, double skin) {
  if (slack_.size() == pairs && revision_ == revision && build_ == build && skin_ == skin) return;
  slack_.assign(pairs, 0);
  revision_ = revision;
  build_ = build;
  skin_ = skin;
  unit_ = skin / kUnitsPerSkin;
}

namespace {

// The shortest edge of a polygon, squared.
double shortest_edge2(std::span<const Vec2> v) {
  double least = INFINITY;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const double d = norm2(v[k + 1 == v.size() ? 0 : k + 1] - v[k]);
    least = d < least ? d : least;  // as std::fmin (a NaN ignored), without its library call
  }
  return least;
}

}  // namespace

void ApartPairs::found_apart(std::size_t p, std::uint32_t i, std::uint32_t j, const Grains& g) {
  slack_[p] = 0;
  const Vec2 oi = g.position(i), oj = g.position(j);
  const double coords = std::fabs(oi.x) + std::fabs(oi.y) + std::fabs(oj.x) + std::fabs(oj.y);
  const double size = g.radius[i] + g.radius[j];
  // An edge not much longer than the ulps of its coordinates has a direction that
  // round-off decides, and the kernel's side tests along its line are then not to be
  // trusted: a review found false overlaps of such grains (edges of 1e-9 at x ~ 6000)
  // at gaps of 1e-8. An edge of length L at coordinates X has its direction off by up
  // to ~2e-16 X / L; edges of at least 1e-8 of the coordinates and sizes keep that below
  // 2e-8, so the side values of points within the pair's size are off by a fiftieth of
  // the margin at most. Grains with shorter edges get no proof.
  const double floor2 = 1e-16 * (coords + size) * (coords + size);
  if (!(shortest_edge2(g.world(i)) >= floor2 && shortest_edge2(g.world(j)) >= floor2)) return;
  const double d = separation_lower_bound(g.world(i), g.world(j));
  const double margin = 1e-6 * size + 1e-12 * coords;
  const double slack = d - margin - static_cast<double>(motion_[i]) - static_cast<double>(motion_[j]);
  // (Rounded down, so the proof only weakens; NaN and a zero unit give no proof.)
  const double units = slack / unit_;
  slack_[p] = units >= 1.0 ? static_cast<std::uint16_t>(std::floor(std::min(units, 65535.0))) : 0;
}

}  // namespace polydem
