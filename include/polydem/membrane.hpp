#pragma once
// The flexible membrane (Sec. 2 of the reference paper, Fig. 1; model.md §3) as a pure
// geometric construction: a closed, simple, counter-clockwise polygon whose vertices
// are vertices of the outer grains and which encloses every grain.
//
// Conventions: SI units; x = horizontal = the paper's axis 3, y = vertical = the
// paper's axis 1 (axial); polygons counter-clockwise. The algorithm and its dependence
// on theta_th are documented in docs/membrane.md.
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "polydem/vec2.hpp"

namespace polydem {

/// A vertex of a grain: grain index and the index of the vertex inside that grain.
struct MembraneVertex {
  std::uint32_t grain = 0;
  std::uint32_t vertex = 0;
  constexpr bool operator==(const MembraneVertex&) const = default;
};

/// Closed counter-clockwise polyline (the last vertex connects back to the first).
/// No two vertices are the same grain vertex and no two are at the same position.
struct Membrane {
  std::vector<MembraneVertex> vertices;
};

struct MembraneOptions {
  /// Bending-angle threshold theta_th in [0, pi): at every re-entrant (inward-turning)
  /// membrane vertex the contour turns inwards by at most theta_th. 0 gives the convex
  /// hull (plus vertices lying exactly on it), larger values follow the pores deeper.
  double theta_th = M_PI / 4.0;
  /// Size of the builder's search-grid cells relative to the default, in [0.25, 16]. A
  /// tuning knob only: the membrane does not depend on it (its orientation tests are
  /// exact, docs/membrane.md, "Exact predicates"), except at coordinates so large that
  /// an ulp nears the grains' size (docs/membrane.md, "Speed"); smaller cells cost
  /// memory, larger ones time.
  double cell_scale = 1.0;
  /// Build from the grains near the boundary only, when the sample is large enough for
  /// it to pay (docs/membrane.md, "The boundary band"). The membrane is the same as
  /// without (the build proves that every query stayed in the band, and builds from all
  /// grains when one did not); off is for cross-checks.
  bool boundary_band = true;
};

/// How a build went (for tests and benchmarks).
struct MembraneBuildInfo {
  std::size_t grains_built = 0;  // grains the returned membrane was built from
  int band_attempts = 0;         // builds from the boundary band tried (0: none)
};

/// Builds the membrane around the grains. Grain g has the counter-clockwise convex
/// world vertices world_vertices[offsets[g] .. offsets[g+1]); offsets has n+1 entries,
/// offsets[0] == 0 and offsets[n] == world_vertices.size().
/// Deterministic: depends only on the input values and their order.
/// Throws std::invalid_argument on malformed offsets, theta_th outside [0, pi), cell_scale
/// outside [0.25, 16],
/// non-finite coordinates, or when all vertices are collinear.
/// Cost: O(V log V) for the hull plus roughly O(M * (L/h)) for the refinement, V the
/// number of vertices, M the membrane size, L/h the edge length in grid cells; with the
/// boundary band, O(V) per try plus the same on the band's vertices (when every try
/// fails, the build from every grain on top: measured up to 2.2 times that build alone).
/// Call it again whenever the packing has moved (e.g. every N steps).
Membrane build_membrane(std::span<const Vec2> world_vertices, std::span<const std::uint32_t> offsets,
                        const MembraneOptions& options = {}, MembraneBuildInfo* info = nullptr);

/// World positions of the membrane vertices, in membrane order.
std::vector<Vec2> membrane_positions(const Membrane& membrane, std::span<const Vec2> world_vertices,
                                     std::span<const std::uint32_t> offsets);
/// The same into `out` (its storage reused: the membrane load calls it every step).
void membrane_positions(const Membrane& membrane, std::span<const Vec2> world_vertices,
                        std::span<const std::uint32_t> offsets, std::vector<Vec2>& out);

/// Signed area enclosed by a closed polygon (positive when counter-clockwise).
/// Computed about the first vertex to limit round-off for polygons far from the origin.
double membrane_area(std::span<const Vec2> positions);
/// Area A enclosed by the membrane.
double membrane_area(const Membrane& membrane, std::span<const Vec2> world_vertices,
                     std::span<const std::uint32_t> offsets);

/// Signed bending (turning) angle of the closed polygon at vertex k, in (-pi, pi]:
/// the angle from the incoming direction p_k - p_{k-1} to the outgoing p_{k+1} - p_k.
/// Positive = convex (left) turn for a CCW polygon, negative = re-entrant turn.
/// The membrane rule is: bending_angle >= -theta_th at every vertex.
double bending_angle(std::span<const Vec2> positions, std::size_t k);

}  // namespace polydem
