#pragma once
// Broadphase: a uniform cell grid over skin-inflated bounding boxes feeds the Verlet
// pair list; the list is rebuilt only when some grain has moved (translation plus
// rotation times its radius) by more than half the skin since the last build, so no
// contact can appear between two non-candidates. Nothing here is O(N^2): grains much
// larger than the typical one (a base plate, a wall) are kept out of the grid and
// tested against every grain, O(N * large).
#include <cmath>
#include <cstdint>
#include <vector>

#include "polydem/grains.hpp"
#include "polydem/pair_list.hpp"

namespace polydem {

class Broadphase {
 public:
  double skin = 0.0;  ///< [m]; 0 chooses 0.1 x the median grain radius at the first build

  /// True when the list must be rebuilt before the narrowphase of this step: there is
  /// none for these grains yet, or some grain has moved too far.
  bool needs_rebuild(const Grains& g) const;
  /// Whether a list has been built for these grains (the reference positions exist).
  bool has_list(const Grains& g) const { return ref_position.size() == g.size(); }
  /// Whether grain i has moved (translation plus rotation times its radius) by more than
  /// half the skin since the last build; only with has_list. The step checks this in the
  /// predictor's pass over the grains (World::predict), which saves a pass of its own.
  bool moved_too_far(const Grains& g, std::size_t i) const { return too_far(motion(g, i)); }
  /// Whether a grain's motion (below) calls for a rebuild: more than half the skin.
  bool too_far(double motion) const { return motion > 0.5 * skin; }
  /// How far any point of grain i can have moved since the last build: its translation
  /// plus its rotation times its radius (a chord is no longer than its arc); only with
  /// has_list.
  double motion(const Grains& g, std::size_t i) const { return motion_of(std::sqrt(translation2(g, i)), g, i); }
  /// motion() in two parts, for a pass that takes the roots of a block of grains at once
  /// (World::predict): the squared translation since the build, and the motion from its
  /// root.
  double translation2(const Grains& g, std::size_t i) const { return norm2(g.position(i) - ref_position[i]); }
  double motion_of(double translation, const Grains& g, std::size_t i) const {
    return translation + std::fabs(g.angle(i) - ref_angle[i]) * g.radius[i];
  }
  /// Rebuilds `pairs` from the current world vertices, keeping history by key.
  void rebuild(const Grains& g, PairList& pairs, bool parallel = false);
  std::uint64_t rebuild_count() const { return rebuilds_; }
  /// For checkpoint restore only.
  void set_rebuild_count(std::uint64_t n) { rebuilds_ = n; }
  /// Reference positions, so that a restart rebuilds at exactly the same steps.
  std::vector<Vec2> ref_position;
  std::vector<double> ref_angle;

 private:
  std::uint64_t rebuilds_ = 0;
};

/// Candidate keys from skin-inflated boxes, sorted; exposed for tests (and the brute-force
/// cross-check there).
std::vector<std::uint64_t> find_candidate_pairs(const Grains& g, double skin, bool parallel = false);

}  // namespace polydem
