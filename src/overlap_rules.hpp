#pragma once
// Thresholds shared by the overlap kernels (overlap.cpp, overlap_batch.cpp): both must
// apply the same rules to give the same bits (docs/geometry.md).
namespace polydem::overlap_rules {

// Two overlap areas below this fraction of (grain size)^2 count as touching: it is the
// round-off level of the Green sums for touching grains (a few ulps of size^2).
inline constexpr double kTouchAreaRel = 1e-13;

// The two-crossing path's sanity bound: an overlap larger than the smaller bounding box
// (times this) cannot happen; if round-off produced one, the general path decides.
inline constexpr double kBoxSlack = 1.0 + 1e-12;

// Largest vertex count of the two-crossing path (one polygon's vertices fit the eight
// lanes of a register, the crossing matrix 64 bits); larger polygons take the general path.
inline constexpr int kTwoCrossingMaxVertices = 8;

// Coordinates (relative to the pair's origin) below this magnitude keep every side-matrix
// product finite (|d| < 4e300), so no NaN can arise from finite inputs in the batch.
inline constexpr double kTameCoordinate = 1e150;

}  // namespace polydem::overlap_rules
