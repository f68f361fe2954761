#pragma once
// A lower bound of the distance between two convex polygons, for the pairs the contacts
// stage may leave out while their grains cannot have met (docs/performance.md, "Pairs
// proven apart").
#include <span>

#include "polydem/vec2.hpp"

namespace polydem {

/// The largest gap between the vertices of a and those of b along the outward normal of
/// an edge of either (a separating axis): a lower bound of the distance between their
/// convex hulls, which holds for the vertices as given, exactly convex or not (rounded
/// world vertices). <= 0 when no edge's normal separates them (they touch or overlap; for
/// two convex polygons that are disjoint, some edge's normal does). Round-off: a few ulps
/// of the products of edge vectors and coordinates relative to a's first vertex; callers
/// keep a margin.
double separation_lower_bound(std::span<const Vec2> a, std::span<const Vec2> b);

}  // namespace polydem
