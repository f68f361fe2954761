#pragma once
// Independent units of work (probes, reloads) on a few threads, with a deterministic
// error: the exception of the lowest-indexed failing unit, whatever the thread count
// and the timing.
#include <cstddef>
#include <functional>

namespace polydem {

/// Runs unit(k) for k = 0 .. units-1 on up to `jobs` threads (the caller's thread is
/// one of them; with jobs > 1 each thread runs its simulations without an OpenMP team).
/// Units are taken in increasing k. When units throw, the exception of the lowest k is
/// rethrown after every thread has stopped: once unit f has failed, units above f are
/// not started, but every unit below f has already been taken and runs to its end, so
/// the lowest failing unit is always run and found.
void run_units(std::size_t units, int jobs, const std::function<void(std::size_t)>& unit);

}  // namespace polydem
