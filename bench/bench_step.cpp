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

#include <algorithm>
#include <chrono>
#include <cstdlib>  // defines __GLIBC__ on glibc
#include <memory>
#include <string>
#include <vector>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "polydem/heap_policy.hpp"
#include "polydem/state_hash.hpp"
#include "pin_cpu.hpp"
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

// The two-thread speed-up as a paired measurement (docs/performance.md, "Two threads at
// 40,000 grains"). On this VM the speed of a vCPU for the 40,000-grain step changes by
// up to ~40 % within minutes, and the two vCPUs need not run at the same speed, so
// BM_Step/200/1 and BM_Step/200/2, seconds apart and with the one-thread run on either
// vCPU, can each catch another phase. Here three worlds of the same scene step in turn,
// `block` steps each per round (an iteration): world A on one thread pinned to the first
// allowed CPU, world B on one thread pinned to the second, world C on two threads on
// those two CPUs. All three do the same work (the same states, hence the same
// rebuilds), within a second of each other. Per round: r0, r1 the one-thread rates on the
// two CPUs, r2 the two-thread rate. Counters (medians over the rounds): `speedup`
// r2 / ((r0 + r1) / 2), against one thread on the mean of the two vCPUs; `vs_faster`
// r2 / max(r0, r1); `asymmetry` max(r0, r1) / min(r0, r1); with the smallest and largest
// speed-up and how many rounds reached 1.8 (issue 5). The three worlds must end with the
// same bits (the label; an error if they differ).
void BM_StepTwoThreadsAlternated(benchmark::State& state) {
  const std::vector<int> allowed = polydem::bench::allowed_cpus();
  if (allowed.size() < 2) {
    state.SkipWithError("needs two allowed CPUs (sched_getaffinity)");
    return;
  }
  const int cpu[2] = {allowed[0], allowed[1]};
  const std::vector<int> both = {cpu[0], cpu[1]};
  // The whole run on the two CPUs: the worlds settle on the default threads after this,
  // so the OpenMP team's threads are made with these two CPUs (a thread inherits its
  // maker's set); the main thread is then pinned to one of them in turn.
  if (!polydem::bench::run_on(both)) {
    state.SkipWithError("sched_setaffinity failed");
    return;
  }
  const auto pin = [&](int c) { return polydem::bench::run_on(c >= 0 ? std::vector<int>{c} : both); };
  polydem::bench::StepSceneOptions so;
  so.side = static_cast<int>(state.range(0));
  const int block = static_cast<int>(state.range(1));
  std::unique_ptr<polydem::World> world[3];
  for (auto& w : world) w = polydem::bench::make_step_world(so);
  const double grain_steps = static_cast<double>(block) * static_cast<double>(world[0]->grains.size());
  // Rate of `block` steps of world w on `threads` threads, the main thread on CPU c (-1:
  // either of the two); 0 if it could not be pinned.
  const auto run = [&](int w, int threads, int c) {
    if (!pin(c)) return 0.0;
#ifdef POLYDEM_HAVE_OPENMP
    omp_set_num_threads(threads);
#else
    (void)threads;
#endif
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < block; ++k) world[w]->step();
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return grain_steps / t;
  };
  struct Round {
    double r0, r1, r2;  // one thread on cpu[0], on cpu[1]; two threads
  };
  std::vector<Round> rounds;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double r0 = run(0, 1, cpu[0]), r1 = run(1, 1, cpu[1]), r2 = run(2, 2, -1);
    if (r0 == 0.0 || r1 == 0.0 || r2 == 0.0) {
      state.SkipWithError("sched_setaffinity failed");
      break;
    }
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    rounds.push_back({r0, r1, r2});
  }
  polydem::bench::run_on(allowed);
#ifdef POLYDEM_HAVE_OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
  if (rounds.empty()) return;  // skipped with its error above
  const std::string h = polydem::hash_hex(polydem::state_hash(*world[0]));
  const std::string hb = polydem::hash_hex(polydem::state_hash(*world[1]));
  const std::string hc = polydem::hash_hex(polydem::state_hash(*world[2]));
  if (hb != h || hc != h) {
    state.SkipWithError(("the worlds ended with other bits: A (one thread, CPU " + std::to_string(cpu[0]) + ") " + h +
                         ", B (one thread, CPU " + std::to_string(cpu[1]) + ") " + hb + ", C (two threads) " + hc)
                            .c_str());
    return;
  }
  // f over the rounds, sorted.
  const auto sorted = [&rounds](auto f) {
    std::vector<double> v;
    for (const Round& r : rounds) v.push_back(f(r));
    std::sort(v.begin(), v.end());
    return v;
  };
  const auto median = [](const std::vector<double>& v) {
    const std::size_t m = v.size();
    return m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
  };
  const std::vector<double> speedup = sorted([](const Round& r) { return r.r2 / (0.5 * (r.r0 + r.r1)); });
  state.counters["speedup"] = median(speedup);
  state.counters["min"] = speedup.front();
  state.counters["max"] = speedup.back();
  state.counters["rounds_at_1.8"] =
      static_cast<double>(std::count_if(speedup.begin(), speedup.end(), [](double r) { return r >= 1.8; }));
  state.counters["rounds"] = static_cast<double>(rounds.size());
  state.counters["vs_faster"] = median(sorted([](const Round& r) { return r.r2 / std::max(r.r0, r.r1); }));
  state.counters["asymmetry"] =
      median(sorted([](const Round& r) { return std::max(r.r0, r.r1) / std::min(r.r0, r.r1); }));
  state.counters["rate_cpu" + std::to_string(cpu[0])] = median(sorted([](const Round& r) { return r.r0; }));
  state.counters["rate_cpu" + std::to_string(cpu[1])] = median(sorted([](const Round& r) { return r.r1; }));
  state.counters["rate_two_threads"] = median(sorted([](const Round& r) { return r.r2; }));
  state.SetLabel("hash=" + h);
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
// args: grid side, steps per block. 20 rounds of 3 x 20 steps, ~17 s at 40,000 grains;
// 400 steps per world, a multiple of the membrane rebuild period.
BENCHMARK(BM_StepTwoThreadsAlternated)->Args({200, 20})->Iterations(20)->UseManualTime()->Unit(benchmark::kMillisecond);
// A short run at 4096 grains for the test suite (bench_two_threads_alternated): it keeps
// the benchmark working and checks its worlds' bits, not the speed.
BENCHMARK(BM_StepTwoThreadsAlternated)->Args({64, 5})->Iterations(4)->UseManualTime()->Unit(benchmark::kMillisecond);
