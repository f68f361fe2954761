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

/// Persistence of finished units (resumable probes and reloads, docs/checkpoint.md):
/// `load(k, out)` returns true and fills `out` when unit k finished in an earlier run;
/// `save(k, result)` records a unit right after it finished (called from its thread).
/// A unit's result must round-trip bit-exactly, so that the analysis after a resume is
/// the one of an uninterrupted run.
template <class T>
struct UnitStore {
  std::function<bool(std::size_t, T&)> load;
  std::function<void(std::size_t, const T&)> save;
};

/// Unit k of `all`: loaded from `store` when it has it, else computed by `run` and saved.
template <class T, class Run>
void load_or_run_unit(const UnitStore<T>* store, std::size_t k, T& out, Run&& run) {
  if (store && store->load && store->load(k, out)) return;
  out = run();
  if (store && store->save) store->save(k, out);
}

}  // namespace polydem
