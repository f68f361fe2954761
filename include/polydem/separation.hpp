#pragma once
// A lower bound of the distance between two convex polygons, for the pairs the contacts
// stage may leave out while their grains cannot have met (docs/performance.md, "Pairs
// proven apart").
#include <span>

#include "polydem/vec2.hpp"

namespace polydem {

/// The largest gap between a and b (both convex, counter-clockwise) along the outward
/// normal of an edge of either (a separating axis): a lower bound of their distance,
/// in exact arithmetic. <= 0 when no edge's line separates them (they touch or overlap).
/// Round-off: a few ulps of the coordinates relative to a's first vertex; callers keep
/// a margin.
double separation_lower_bound(std::span<const Vec2> a, std::span<const Vec2> b);

}  // namespace polydem
