#pragma once
// Exact geometric predicates on double coordinates.
//
// Why: a rounded orientation can have the wrong sign, or come out exactly 0, for nearly
// collinear points, and a construction that branches on it (the membrane builder's hull,
// its segment-crossing and inside-a-grain tests) can then give results that depend on
// incidental choices such as its grid cells (docs/membrane.md, "Exact predicates").
// orient_sign gives the sign the determinant has in exact arithmetic on the input
// values, so such decisions are functions of the input alone.
#include <cmath>
#include <cstdint>
#include <vector>

#include "polydem/vec2.hpp"

namespace polydem {

namespace detail {
/// The exact stage of orient_sign, for the cases its filter cannot decide (rare:
/// nearly collinear points); out of line so that the filter inlines.
int orient_sign_exact(Vec2 a, Vec2 b, Vec2 c);
}  // namespace detail

/// Sign (+1, 0, -1) of cross(b - a, c - a), evaluated exactly: +1 when a, b, c turn
/// counter-clockwise, 0 when they are exactly collinear. A rounded evaluation decides
/// when its error bound allows (Shewchuk's filter), otherwise the six products of the
/// expanded determinant are summed without error. Assumes finite coordinates with
/// magnitudes between ~1e-138 (2^-458: products of differences of nearby values must not
/// underflow) and ~1e150 (products must not overflow), or 0; DEM coordinates in metres
/// are far inside that range.
inline int orient_sign(Vec2 a, Vec2 b, Vec2 c) {
  // Filter: Shewchuk's orient2d stage A ("Adaptive precision floating-point arithmetic
  // and fast robust geometric predicates", 1997), with the bound taken over |l| + |r|
  // whatever the signs, which needs no branch on them (they are data, a coin toss for
  // the branch predictor). When the signs differ, or one product is 0, |det| = |l| + |r|
  // passes the test, and rightly: a rounded difference keeps the sign of the exact one,
  // so the rounded determinant then has the exact sign.
  const double l = (a.x - c.x) * (b.y - c.y), r = (a.y - c.y) * (b.x - c.x);
  const double det = l - r;
  constexpr double eps = 0x1p-53;  // half an ulp of 1
  constexpr double bound = (3.0 + 16.0 * eps) * eps;
  if (std::abs(det) >= bound * (std::abs(l) + std::abs(r))) [[likely]]
    return (det > 0.0) - (det < 0.0);
  return detail::orient_sign_exact(a, b, c);
}

/// Andrew's monotone chain with exact orientations: the counter-clockwise convex hull of
/// the points pos(k), k < n, with use(k), which must be distinct and sorted by x, then y.
/// Returns their indices; collinear points are dropped, so fewer than 3 means all the
/// points used are collinear. (The membrane's hull and its boundary band's.)
template <class Pos, class Use>
std::vector<std::uint32_t> monotone_chain(std::uint32_t n, Pos&& pos, Use&& use) {
  std::vector<std::uint32_t> h;  // grows to the hull's size (the hull of a packing is short)
  std::uint32_t last = 0;        // the last point used
  const auto turns_left = [&](std::uint32_t k) { return orient_sign(pos(h[h.size() - 2]), pos(h.back()), pos(k)) > 0; };
  for (std::uint32_t k = 0; k < n; ++k) {  // lower chain
    if (!use(k)) continue;
    last = k;
    while (h.size() >= 2 && !turns_left(k)) h.pop_back();
    h.push_back(k);
  }
  const std::size_t lower = h.size() + 1;
  for (std::uint32_t k = last; k-- > 0;) {  // upper chain
    if (!use(k)) continue;
    while (h.size() >= lower && !turns_left(k)) h.pop_back();
    h.push_back(k);
  }
  if (!h.empty()) h.pop_back();  // the first point again
  return h;
}

}  // namespace polydem
