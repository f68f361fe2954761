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

void ApartPairs::found_apart(std::size_t p, std::uint32_t i, std::uint32_t j, const Grains& g) {
  const double d = separation_lower_bound(g.world(i), g.world(j));
  const Vec2 oi = g.position(i), oj = g.position(j);
  const double margin = 1e-6 * (g.radius[i] + g.radius[j]) +
                        1e-12 * (std::fabs(oi.x) + std::fabs(oi.y) + std::fabs(oj.x) + std::fabs(oj.y));
  const double slack = d - margin - static_cast<double>(motion_[i]) - static_cast<double>(motion_[j]);
  // (Rounded down, so the proof only weakens; NaN and a zero unit give no proof.)
  const double units = slack / unit_;
  slack_[p] = units >= 1.0 ? static_cast<std::uint16_t>(std::floor(std::min(units, 65535.0))) : 0;
}

}  // namespace polydem
