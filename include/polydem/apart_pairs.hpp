#pragma once
// Pairs proven apart: candidate pairs the contacts stage may leave out of the narrowphase
// because their grains cannot have met since the kernel last found them apart
// (docs/performance.md, "Pairs proven apart"). Leaving them out changes no result: such a
// pair is not in contact and has no history, which is what the kernel would find again.
//
// The proof. Every point of grain i is within motion_i of where it was at the pair list's
// build (Broadphase::motion: translation plus rotation times the radius; the convex hull
// of a grain's vertices moves no more than they do). If the kernel found i and j apart at
// a step where the hulls of their (rounded) world vertices were at least d apart
// (separation_lower_bound, which assumes no convexity of the rounded vertices) and their
// motions were m_i, m_j, then at a later step with motions m_i', m_j' (same build) the
// hulls are at least d - (m_i + m_j) - (m_i' + m_j') apart: each point has moved by at
// most its motion then plus its motion now. The pair is left out while the slack
// s = d - margin - (m_i + m_j) exceeds m_i' + m_j'. The margin (a millionth of the radii,
// and 1e-12 of the coordinates) covers the round-off of d and the world vertices'
// departures from a rigid motion (a few ulps of the coordinates and radii per step):
// the pairs left out are disjoint, with hulls apart by far more than the kernel's
// tolerance for touching. The kernel finds no overlap for them: tested on random pairs
// apart by just over the margin; a review's fuzz of needles and slivers found it
// reporting overlaps of disjoint grains only at gaps below a fifth of the margin, and at
// edges too short for their coordinates, whose grains get no proof (found_apart).
#include <cstdint>
#include <span>
#include <vector>

#include "polydem/grains.hpp"

namespace polydem {

class ApartPairs {
 public:
  /// Grain i's motion since the build (the predictor's Verlet check), kept as a float no
  /// smaller than it.
  void set_motion(std::size_t i, double motion) { motion_[i] = at_least(motion); }
  /// Sizes the motions for n grains (their values are set by set_motion or reset_motions).
  void resize_motions(std::size_t n) { motion_.resize(n); }
  /// The list was rebuilt: every grain is where the build saw it. (Only for tighter
  /// proofs at the rebuild's step: the motions measured from the old build are larger.)
  void reset_motions();

  /// Before the contacts stage: forgets every proof unless the slacks were formed for
  /// this list (revision), this build (the motions' reference) and this skin (their
  /// unit), and sizes them.
  void begin_step(std::size_t pairs, std::uint64_t revision, std::uint64_t build, double skin);

  /// Whether pair p of grains i, j is proven apart (and may be left out).
  bool left_out(std::size_t p, std::uint32_t i, std::uint32_t j) const {
    return slack_[p] * unit_ > static_cast<double>(motion_[i]) + static_cast<double>(motion_[j]);
  }
  /// The kernel's verdict on pair p: apart (then its slack is formed from the world
  /// vertices) or overlapping (no proof).
  void found_apart(std::size_t p, std::uint32_t i, std::uint32_t j, const Grains& g);
  void found_overlapping(std::size_t p) { slack_[p] = 0; }

  std::size_t memory_bytes() const {
    return motion_.capacity() * sizeof(float) + slack_.capacity() * sizeof(std::uint16_t);
  }

 private:
  // x as a float no smaller than x (NaN stays NaN, and proves nothing): a float rounds
  // by less than 2^-24 of the value, so a millionth of it is a wide enough step (values
  // below ~1e-38 round by up to ~1e-45 absolutely, within the margin of found_apart).
  static float at_least(double x) { return static_cast<float>(x + 1e-6 * __builtin_fabs(x)); }

  // A slack is kept in 16 bits (2 B per pair instead of 4: the world stays under 1 KiB
  // per grain), rounded down to a multiple of the unit skin / 8192 (about 1e-5 radii, a
  // loss of nothing that matters) and capped at 8 skins: 0 is no proof.
  static constexpr double kUnitsPerSkin = 8192.0;
  std::vector<float> motion_;         // per grain
  std::vector<std::uint16_t> slack_;  // per pair, in units
  double unit_ = 0.0, skin_ = 0.0;
  std::uint64_t revision_ = 0, build_ = 0;
};

namespace detail {
/// Testing hook: with false, the contacts stage puts every pair through the kernel, also
/// those proven apart (the same results: tested). Not thread-safe: call only while no
/// step runs.
void set_leave_out_apart_pairs(bool on);
bool leave_out_apart_pairs();
}  // namespace detail

}  // namespace polydem
