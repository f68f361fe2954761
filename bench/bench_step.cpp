// The whole step (broadphase, contacts with history, membrane, Gear, damping) on dense
// Voronoi packings under isotropic membrane load (step_scene.hpp). A fixed number of
// steps per run, so the state hash printed as the label is comparable between thread
// counts and between builds (Jolt PerformanceTest practice): the 1- and 2-thread runs
// of one size must show the same hash.
#include <benchmark/benchmark.h>

#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

#include <sys/resource.h>

#include <cstdlib>  // defines __GLIBC__ on glibc
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "polydem/heap_policy.hpp"
#include "polydem/state_hash.hpp"
#include "step_scene.hpp"

namespace {

// The heap policy of the polydem program, set before benchmark_main runs anything.
const bool kHeapPolicy = (polydem::use_returning_heap(), true);

void BM_Step(benchmark::State& state) {
  const int side = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
#ifdef POLYDEM_HAVE_OPENMP
  omp_set_num_threads(threads);
#endif
  polydem::bench::StepSceneOptions so;
  so.side = side;
  auto w = polydem::bench::make_step_world(so);
  const double c0 = static_cast<double>(w->pairs.active_count());
  std::uint64_t steps = 0;
  for (auto _ : state) {
    w->step();
    ++steps;
  }
  const double c1 = static_cast<double>(w->pairs.active_count());
  const double n = static_cast<double>(w->grains.size());
  const double contacts = 0.5 * (c0 + c1);
  state.SetItemsProcessed(static_cast<std::int64_t>(steps * w->grains.size()));
  state.counters["grains"] = n;
  state.counters["threads"] = threads;
  state.counters["contacts_per_grain"] = contacts / n;
  state.counters["candidates_per_grain"] = static_cast<double>(w->pairs.size()) / n;
  state.counters["ns_per_contact"] = benchmark::Counter(contacts * static_cast<double>(steps) * 1e-9,
                                                        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["rebuilds"] = static_cast<double>(w->broadphase.rebuild_count());
  state.SetLabel("hash=" + polydem::hash_hex(polydem::state_hash(*w)));
#ifdef POLYDEM_HAVE_OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

// One Verlet rebuild (Broadphase::rebuild: the candidate search and PairList::replace)
// of the settled packing. Third argument 1: with the heap policy above, so each rebuild
// maps and faults in its transients afresh; 0: with glibc's mmap and trim thresholds at
// 64 MiB for the benchmark's duration, so the heap keeps them. `faults` counts the minor page
// faults per rebuild (docs/performance.md, "Page faults of the rebuilds"). Results do not
// depend on the thread count (the same keys in the same order); the label is the
// world's hash.
long minor_faults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}
void BM_VerletRebuild(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(1));
#ifdef POLYDEM_HAVE_OPENMP
  omp_set_num_threads(threads);
#endif
  polydem::bench::StepSceneOptions so;
  so.side = static_cast<int>(state.range(0));
  auto w = polydem::bench::make_step_world(so);
  const bool parallel = w->parallel();
  std::int64_t rebuilds = 0;
  const bool policy = state.range(2) != 0;
  const auto thresholds = [](int mmap, int trim) {
#if defined(__GLIBC__)
    mallopt(M_MMAP_THRESHOLD, mmap);
    mallopt(M_TRIM_THRESHOLD, trim);
#else
    (void)mmap, (void)trim;
#endif
  };
  if (!policy) thresholds(64 << 20, 64 << 20);
  w->broadphase.rebuild(w->grains, w->pairs, parallel);  // (the heap then holds the transients)
  const long f0 = minor_faults();
  for (auto _ : state) {
    w->broadphase.rebuild(w->grains, w->pairs, parallel);
    ++rebuilds;
  }
  if (!policy) thresholds(128 << 10, 128 << 10);  // use_returning_heap's (glibc's default trim threshold)
  state.counters["faults"] = static_cast<double>(minor_faults() - f0) / static_cast<double>(rebuilds);
  state.counters["grains"] = static_cast<double>(w->grains.size());
  state.counters["threads"] = threads;
  state.SetLabel("hash=" + polydem::hash_hex(polydem::state_hash(*w)));
#ifdef POLYDEM_HAVE_OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

}  // namespace

// args: grid side (20 -> 400 grains, 63 -> 3969, 200 -> 40,000), OpenMP threads. The
// world opens OpenMP regions only from WorldSettings::parallel_min_grains = 4000 grains,
// so 3969 grains would stay serial: the "4k" size is 64 x 64 = 4096 grains.
// Iterations are fixed multiples of the membrane rebuild period (100 steps).
BENCHMARK(BM_Step)->Args({20, 1})->Iterations(2000)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Step)->Args({64, 1})->Args({64, 2})->Iterations(500)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Step)->Args({200, 1})->Args({200, 2})->Iterations(100)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VerletRebuild)
    ->Args({200, 1, 1})
    ->Args({200, 2, 1})
    ->Args({200, 1, 0})
    ->Args({200, 2, 0})
    ->Iterations(20)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
