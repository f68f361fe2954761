#pragma once
// When the sweeps over the pairs fetch grain data ahead of use (software prefetch;
// docs/performance.md, "Fetching ahead at 40,000 grains"). The contacts stage and the
// damping sweep visit the grains in the pairs' order; in a large sample a pair's second
// grain (a row of the sample away from its first) or, in the damping sweep, any grain
// of a colour misses the caches. Prefetching moves loads earlier and changes no result.
#include <cstddef>

namespace polydem::fetch_ahead {

/// Grain count from which the sweeps fetch ahead: 8192 by default (64-byte grain states
/// outgrow a core's 0.5-1 MiB L2 there; below, the prefetches only cost instructions).
std::size_t min_grains();

/// Whether a sample of `grains` grains fetches ahead.
inline bool on(std::size_t grains) { return grains >= min_grains(); }

}  // namespace polydem::fetch_ahead
