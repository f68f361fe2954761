#pragma once
// The boundary band of a packing: the grains that can matter to its membrane, so that a
// build can leave the interior out (docs/membrane.md, "The boundary band").
//
// P is the convex hull of the vertices that are extreme in eight directions. Its corners
// are input vertices, so P lies inside the convex hull H of all of them, and a point
// farther than D inside every edge line of P is farther than D from H's boundary (its
// disk of radius D lies in P, hence in H). The band of depth D is the rest: the points
// that some edge line of P has at a signed inner distance of at most D. The builder
// proves, query by query, that what it looked at lies in the band (Builder's `band_`),
// and the band's selection holds every grain that reaches into it.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "polydem/vec2.hpp"

namespace polydem::membrane_band {

/// An edge line of P: a point on it and its unit inner normal.
struct Line {
  Vec2 a, n;
};

class Band {
 public:
  /// The band around the vertices v (finite); nullopt when their extremes span no
  /// triangle (a line or a point: nothing can be left out then).
  static std::optional<Band> around(std::span<const Vec2> v);

  /// Signed distance of p inside the nearest edge line of P (negative outside P).
  double depth(Vec2 p) const;

  /// The least depth of a band that holds the convex hull of the corners: over the edge
  /// lines of P, the least of the corners' largest inner distance (a band of depth d
  /// holds every point that one edge line has within d).
  double depth_holding(std::span<const Vec2> corners) const;

  /// False when the coordinates are so large against the sample (more than 1e3 times
  /// its bounding box's diagonal) that their rounding (an ulp of the coordinates) could
  /// approach the margin: the band is then not used.
  bool precise_enough() const { return max_abs_ <= 1e3 * diagonal_; }

  /// Allowance for the rounding of the distances and of the corners the builder checks
  /// (1e-9 of the bounding box's diagonal; with precise_enough(), over 1e3 times an ulp of the
  /// coordinates): enlarges what is checked and what is selected.
  double margin = 0.0;

 private:
  std::vector<Line> lines_;
  double diagonal_ = 0.0, max_abs_ = 0.0;
};

/// The mean and the largest diagonal of the grains' bounding boxes (a box's diagonal
/// bounds its grain's diameter): the band's first depth, and select's shortcut.
struct GrainSizes {
  double mean = 0.0, max = 0.0;
};
GrainSizes grain_sizes(std::span<const Vec2> v, std::span<const std::uint32_t> off);

/// The grains with a vertex at depth <= d, whole and in input order, in the builder's
/// input form; `grains` maps a selected grain to its input index. These are all the
/// grains with any point at depth <= d: the depth, a minimum of linear functions, is
/// concave, so over a convex grain it is least at a vertex.
struct Selection {
  std::vector<Vec2> vertices;
  std::vector<std::uint32_t> offsets{0};
  std::vector<std::uint32_t> grains;
};
/// `diameter` bounds every grain's diameter: a grain whose first vertex is deeper than
/// d + diameter has no vertex at depth <= d (depth changes no faster than position).
Selection select(const Band& band, std::span<const Vec2> v, std::span<const std::uint32_t> off, double d,
                 double diameter);

}  // namespace polydem::membrane_band
