#pragma once
// Intersection of two convex polygons and the contact line derived from it
// (Sec. 2 of the reference paper, Eq. 1; model.md §2; docs/geometry.md).
//
// Contact-line rule. The boundary of the overlap polygon a ∩ b alternates between
// chains of a's boundary (lying inside b) and chains of b's boundary (lying inside a),
// separated by the crossing points of the two boundaries. Let
//     S_b = sum over the b-chains of (chain end - chain start)   (b traversed CCW),
//     S_a = sum over the a-chains of (chain end - chain start)   (a traversed CCW).
// Because the overlap boundary is closed, S_a = -S_b; the contact line uses S = S_b (the
// reference path computes (S_b - S_a) / 2, equal up to round-off), so swapping a and b
// flips S. With two crossings, S = p2 - p1 is the paper's contact
// line (p1 = where b's boundary enters a, p2 = where it leaves). With 2k crossings S is
// the vector sum of the k chords; a newly appearing pair of crossings starts with a chord
// of zero length, so S varies continuously.
//     L      = max(|S|, kContactLengthFloor * sqrt(area))
//     normal = unit((S.y, -S.x) + max(0, Lfloor - |S|) * u),
//              u = unit(centroid(a) - centroid(b)) (or +x when the centroids coincide)
//              i.e. S rotated by -90 deg, which points from b (grain j) into a (grain i);
//              the fallback direction u blends in continuously when the chord is short
//              (full containment, identical polygons: S = 0, normal = u).
//     depth  = area / L                                        (Eq. 1 overlap length)
//     p1, p2 = the two crossing points when there are exactly two; otherwise
//              centroid -/+ (L/2) * t with t = perp(normal).
// Degenerate rules (collinear edges, touching, vertex on edge) are in docs/geometry.md.
#include <cstddef>
#include <cstdint>
#include <span>

#include "polydem/vec2.hpp"

namespace polydem {

/// Largest vertex count accepted by intersect_convex. The kernel uses fixed-size stack
/// arrays of this size (no heap allocation in the contact loop); a grain of a Voronoi
/// tessellation has about 6 vertices, so 32 is a generous bound. Larger inputs make
/// intersect_convex return false (checked at grain construction by the caller).
inline constexpr int kMaxPolygonVertices = 32;

/// Lower bound of the contact line length relative to sqrt(overlap area). Keeps the
/// overlap length (area / L) bounded by sqrt(area) / kContactLengthFloor when the chord
/// degenerates (containment, identical grains, sharp deep corners).
inline constexpr double kContactLengthFloor = 0.5;

/// Result of intersecting grain i (polygon a) with grain j (polygon b). What the contact
/// law and the contacts stage read (centroid, normal, depth) lies in the first eight
/// doubles, which the law's vector lanes take as one 8 x 8 block (law_lanes.cpp).
struct Overlap {
  double area = 0.0;        ///< area of the overlap polygon (>= 0)
  Vec2 centroid;            ///< centroid of the overlap polygon: point of force application
  Vec2 normal{1.0, 0.0};    ///< unit normal of the contact line, pointing from j (b) towards i (a)
  /// Overlap length dx_n = area / L (Eq. 1). Defined by the rules in overlap.cpp,
  /// never NaN.
  double depth = 0.0;
  double length = 0.0;      ///< contact line length L (after the floor above)
  int crossings = 0;        ///< number of boundary crossing points found
  Vec2 p1, p2;              ///< end points of the contact line (the crossing points when there are two)
  Vec2 chord;               ///< S: raw sum of the chords (before the length floor)
};

/// Fills `out` and returns true when the polygons overlap with positive area.
/// Both inputs are convex and counter-clockwise. Returns false (and leaves `out`
/// with area 0) when they are disjoint or only touch.
bool intersect_convex(std::span<const Vec2> a, std::span<const Vec2> b, Overlap& out);

/// A pair's hint: the two crossings of its last two-crossing overlap, kOverlapHintValid |
/// qe | ql << 6 with qe = 8 k1 + i1 (b's edge k1 enters a through a's edge i1) and ql the
/// leaving one; 0 for none. A wide pair (a polygon of 9..16 vertices, has_wide_hints)
/// keeps kOverlapHintValid | k1 | i1 << 4 | lb << 8 | la << 10 instead, with the leaving
/// crossing at b's edge k2 = (k1 + lb) mod m and a's edge i2 = (i1 - la) mod n: only
/// chains of at most two vertices (lb, la <= 2) can certify, so 12 bits hold them too. Where the hint certifies (both
/// crossings with strict signs, chains of at most two vertices strictly inside the other polygon), the overlap is taken
/// from those crossings (docs/geometry.md, "The last step's crossings"), so the result depends on the hint: it is part
/// of a pair's state.
inline constexpr std::uint16_t kOverlapHintValid = 0x8000;

/// intersect_convex starting from `hint`; `next` gets the hint for the pair's next step.
bool intersect_convex(std::span<const Vec2> a, std::span<const Vec2> b, Overlap& out, std::uint16_t hint,
                      std::uint16_t& next);

/// One pair of intersect_convex_batch: grain i's polygon a and grain j's polygon b.
struct OverlapQuery {
  std::span<const Vec2> a, b;
};

/// Whether intersect_convex_batch gives a pair of polygons with n and m vertices to its
/// vector lanes (when it has them, detail::overlap_batch_lanes); others go to
/// intersect_convex one by one. Callers that fill the lanes in chunks count with it.
constexpr bool fits_overlap_lanes(std::size_t n, std::size_t m) { return n >= 3 && m >= 3 && n <= 8 && m <= 8; }

/// Largest vertex count of a wide pair's polygons (the wide hint's 4-bit indices).
inline constexpr std::size_t kWideHintMaxVertices = 16;
/// Whether a pair of polygons with n and m vertices is wide: too large for the eight-vertex
/// lanes, small enough for the wide hint (kOverlapHintValid's comment). Wide pairs with a
/// hint take the walk from their last crossings too, in vector lanes of their own
/// (docs/geometry.md, "Wide pairs").
constexpr bool has_wide_hints(std::size_t n, std::size_t m) {
  return n >= 3 && m >= 3 && n <= kWideHintMaxVertices && m <= kWideHintMaxVertices && !fits_overlap_lanes(n, m);
}

/// intersect_convex on each pair of `q`: hit[k], out[k] (and hint_out[k]) are, bit for bit,
/// what intersect_convex(q[k].a, q[k].b, out[k], hint_in[k], hint_out[k]) returns and
/// writes (tested); without hint_in, with hint 0 for every pair; without hint_out, the
/// next hints are dropped. hint_in and hint_out hold q.size() elements each and may be
/// the same array (each pair's hint is read before its next one is written). On AVX-512 it
/// evaluates eight pairs per pass, one pair per vector lane, so that the long dependency
/// chains of one pair (crossing search, divisions, Green sums) run side by side with
/// seven others instead of one after another; pairs that need the general rules
/// (containment, a round-off tie in the crossings, a vertex exactly on an edge line
/// without a certified hint, a short chord) are handed to intersect_convex. `out` and `hit` hold q.size() elements.
/// Returns how many pairs the vector lanes settled (0 without the lanes: see
/// detail::overlap_batch_lanes): a figure for tests and benchmarks, not part of the result.
/// With `lanes`, adds the eight-lane passes run and the pairs given to them: a pass that
/// does not fill its lanes costs as much as a full one, so callers count how full they
/// keep them (World::contacts_stage, StepProfile). Only the passes of pairs that fit the
/// lanes are counted; the wide pairs' passes (has_wide_hints) are rarely full by design.
struct OverlapLaneCounts {
  std::uint64_t passes = 0, pairs = 0;
};
/// With `line_ends` false, a pair the vector lanes settle gets Overlap's first eight doubles
/// only (area, centroid, normal, depth, length, crossings), and its p1, p2 and chord are
/// left as they were: for callers that read none of them (the contact law; a second block
/// of the lanes' results to transpose and store took ~1.2 % of a 400-grain step). Pairs
/// without overlap, and those intersect_convex computes, get every field.
std::size_t intersect_convex_batch(std::span<const OverlapQuery> q, Overlap* out, bool* hit,
                                   OverlapLaneCounts* lanes = nullptr, const std::uint16_t* hint_in = nullptr,
                                   std::uint16_t* hint_out = nullptr, bool line_ends = true);

/// Reference implementation: the robust path intersect_convex falls back to (clipped-edge
/// Green sums over both boundaries, O(n m), no boundary topology). Same contract and the
/// same results up to round-off, about twice as slow; for tests and debugging.
bool intersect_convex_reference(std::span<const Vec2> a, std::span<const Vec2> b, Overlap& out);

namespace detail {
/// Testing hook: caps the SIMD level of the kernel (0 = SSE2/scalar, 1 = AVX2,
/// 2 = AVX-512F; negative = best the CPU has, the default). Every level gives bit-identical
/// results. Not thread-safe: call only while no kernel runs.
void set_overlap_simd_limit(int level);
/// SIMD level in use (after the cap).
int overlap_simd_level();
/// Whether intersect_convex_batch has its vector lanes on this CPU (AVX-512 F, CD and BW)
/// at the current SIMD cap; without them it is the pair-by-pair loop.
bool overlap_batch_lanes();
/// Testing hook: with false, intersect_convex_batch forms its side matrices with plain
/// AVX-512F instructions even where VBMI2's double shift is there (same bits; tested).
/// Not thread-safe: call only while no kernel runs.
void set_overlap_batch_vbmi2(bool allowed);
}  // namespace detail

}  // namespace polydem
