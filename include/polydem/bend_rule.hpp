#pragma once
// The membrane's bending rule at a candidate vertex c of edge (a, b) (docs/membrane.md,
// "Refinement"): atan2(s, d) <= theta_th, with s = max(0, cross(b - a, c - a)) >= +0 and
// d = dot(c - a, b - c). The refinement asks it of every position it ranks, so it is
// decided without the atan2 where that is safe, with the atan2's own verdict.
#include <cmath>

namespace polydem {

class BendRule {
 public:
  explicit BendRule(double theta)
      : theta_(theta),
        quick_(theta >= kQuickMin && theta <= kQuickMax),
        tan_below_(std::tan(theta) * (1.0 - kMargin)),
        tan_above_(std::tan(theta) * (1.0 + kMargin)) {}

  /// atan2(s, d) <= theta, for s >= +0: the same verdict as the atan2 on every input.
  bool admits(double s, double d) const {
    // Without the atan2 where s / d is below tan(theta) (1 - margin) or above tan(theta)
    // (1 + margin), d > 0, or where d <= 0 (a bend of pi/2 or more). With the margin 1e-8
    // such a ratio's angle is at least ~1e-8 sin(theta) cos(theta) from theta (~1e-11
    // radians at theta = 1e-3, ~7e-10 at 1.5: over 10^6 ulps of theta), far more than the
    // rounding of tan(theta) times the margins and of glibc's atan2 (an ulp or so each)
    // can move either side (the comparisons with the rounded products s > d t and s < d t
    // hold exactly too); and atan2(s > 0, d <= 0) >= pi/2 rounded > 1.5. Other theta,
    // s = 0 and the ratios in between take the atan2.
    if (quick_ && s > 0.0) {
      if (d <= 0.0 || s > d * tan_above_) return false;
      if (s < d * tan_below_) return true;
    }
    return std::atan2(s, d) <= theta_;
  }

 private:
  static constexpr double kQuickMin = 1e-3, kQuickMax = 1.5, kMargin = 1e-8;
  double theta_;
  bool quick_;
  double tan_below_, tan_above_;
};

}  // namespace polydem
