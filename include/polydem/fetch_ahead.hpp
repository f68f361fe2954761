#pragma once
/// When the sweeps over the pairs fetch grain data ahead of use (software prefetch;
/// docs/performance.md, "Fetching ahead at 40,000 grains"). The contacts stage and the
/// damping sweep visit the grains in the pairs' order. In a large sample a pair's second
/// grain lies a row of the sample away from its first, and the damping sweep meets a
/// region's pairs colour by colour, so their data miss the caches. Prefetching only moves
/// loads earlier: no result changes.
#include <cstddef>

namespace polydem::fetch_ahead {

/// Grain count from which the sweeps fetch ahead. The default, 8192 grains, is where the
/// 64-byte grain states of the damping sweep outgrow a core's 0.5-1 MiB L2; measured, the
/// step gains from 16,384 grains up and not yet at 8,100 (docs/performance.md, the table
/// under "Fetching ahead at 40,000 grains").
std::size_t min_grains();

/// Whether a sample of `grains` grains fetches ahead.
inline bool on(std::size_t grains) { return grains >= min_grains(); }

}  // namespace polydem::fetch_ahead

namespace polydem::detail {
/// Testing hook: fetch ahead from `n` grains (0: always; SIZE_MAX: never). Results do not
/// depend on it (tested). Not thread-safe: call while no world runs.
void set_fetch_ahead_min_grains(std::size_t n);
/// Testing hook: back to the default threshold.
void reset_fetch_ahead_min_grains();
}  // namespace polydem::detail
