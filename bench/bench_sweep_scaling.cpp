// Sweep scaling (issue 5, "Sweeps"): N probes on C cores must take at most
// 1.1 x (N / C) x the time of one probe. The probe is the sweep's unit of work (a unit is
// a preparation plus its probes, probe.hpp, sweep.hpp); the baseline, one probe on one
// thread, is measured in the same iteration as the N probes, so the ratio is taken in
// one run on the same loaded machine (docs/performance.md, "Sweep scaling").
//
// Workload: the paper's default 400-grain sample and parameters (examples/experiments/
// paper.toml) with t_0 = 100 t_s instead of 1250 t_s, so that one probe (ramp, relax,
// ramp back, relax: 3 t_0 = 10,000 steps) takes about 2 s; every probe of one
// benchmark has the same fixed schedule, hence the same number of steps. Base state:
// isotropic p0 = 1e-3 k_n, then q = p/4, at equilibrium. Drift correction is off, so
// exactly N units run.
//
//   ./build/bench/polydem_bench --benchmark_filter=ProbeScaling
//
// Counters: one_probe_s (one probe, one thread: the mean over the C CPUs, each pinned;
// one_probe_cpuK_s each), n_probes_s (N probes on C threads), ratio = n_probes_s /
// ((N / C) one_probe_s): 1 is perfect scaling, the target is <= 1.1; ratio_vs_faster
// takes the fastest CPU's probe instead; ratio_vs_schedule = n_probes_s over the
// shortest time N probes could take at the C CPUs' measured speeds, each probe on one CPU (what the sweep's
// dispatch and threads cost, apart from vCPUs the host runs at different speeds).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include "polydem/experiment.hpp"
#include "polydem/probe.hpp"
#include "polydem/read_file.hpp"
#include "polydem/stress_path.hpp"
#include "pin_cpu.hpp"

namespace {

using namespace polydem;

/// examples/experiments/paper.toml with t_0 = 100 t_s and no drift correction ([probes]
/// is its last table, so the key is appended there).
std::string experiment_text() {
  const std::string path = std::string(POLYDEM_SOURCE_DIR) + "/examples/experiments/paper.toml";
  std::string s = polydem::try_read_file(path).value_or("");
  const std::string from = "t0_over_ts = 1250.0";
  const auto at = s.find(from);
  if (at == std::string::npos) throw std::runtime_error("bench_sweep_scaling: cannot read t0_over_ts of " + path);
  s.replace(at, from.size(), "t0_over_ts = 100.0");
  return s + "drift_correction = false\n";
}

struct Base {
  ExperimentConfig cfg;
  std::unique_ptr<Specimen> state;
};

const Base& base() {
  static const Base b = [] {
    Base r;
    r.cfg = load_experiment_from_string(experiment_text(), "paper.toml (bench_sweep_scaling.cpp)");
    r.state = make_specimen(r.cfg);
    const std::vector<StressPoint> targets = {StressPoint{r.cfg.p0, r.cfg.p0},
                                              StressPoint::from_pq(r.cfg.p0, r.cfg.probes.q_over_p * r.cfg.p0)};
    if (run_path(*r.state, r.cfg, targets, {}, nullptr) != StressPath::Event::Finished)
      throw std::runtime_error("bench_sweep_scaling: the base state found no equilibrium");
    return r;
  }();
  return b;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// range(0) = C threads, range(1) = N probes.
///
/// The reference, one probe on one thread, is taken on each of the first C CPUs the
/// process may use, pinned, and their times averaged: this VM's vCPUs need not run at
/// the same speed (docs/performance.md, "Sweep scaling"), and an unpinned probe would
/// time whichever the scheduler chose. With C = 1 everything runs on the first CPU.
void BM_ProbeScaling(benchmark::State& st) {
  const int cores = static_cast<int>(st.range(0));
  const int n = static_cast<int>(st.range(1));
  const std::vector<int> allowed = bench::allowed_cpus();
  if (allowed.size() < static_cast<std::size_t>(cores)) {
    st.SkipWithError("fewer allowed CPUs than C (sched_getaffinity)");
    return;
  }
  const Base& b = base();
  const double amplitude = b.cfg.probes.amplitude_over_p * b.cfg.p0;
  const std::vector<double> all = probe_directions(n);
  const std::vector<int> used(allowed.begin(), allowed.begin() + cores);
  std::vector<double> one(static_cast<std::size_t>(cores));
  double many = 0.0;
  bool pinned = true;
  for (auto _ : st) {
    double total = 0.0;
    for (int c = 0; c < cores && pinned; ++c) {
      pinned = bench::run_on({used[static_cast<std::size_t>(c)]});
      const auto t0 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(run_probes(*b.state, b.cfg, {all[0]}, amplitude, 1));
      one[static_cast<std::size_t>(c)] = seconds_since(t0);
      total += one[static_cast<std::size_t>(c)];
    }
    // The N probes' threads inherit the caller's CPUs: the C measured ones for C > 1; with
    // C = 1 the caller stays on the first CPU, where its reference ran.
    if (pinned && cores > 1) pinned = bench::run_on(used);
    if (!pinned) {
      st.SkipWithError("sched_setaffinity failed");
      break;
    }
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(run_probes(*b.state, b.cfg, all, amplitude, cores));
    many = seconds_since(t0);
    st.SetIterationTime(total + many);
  }
  bench::run_on(allowed);
  if (!pinned) return;
  double mean = 0.0, fastest = one[0];
  for (int c = 0; c < cores; ++c) {
    const double t = one[static_cast<std::size_t>(c)];
    st.counters["one_probe_cpu" + std::to_string(used[static_cast<std::size_t>(c)]) + "_s"] = t;
    mean += t / cores;
    fastest = std::min(fastest, t);
  }
  // The shortest time N probes can take on these C CPUs at the speeds just measured, each
  // probe on one CPU: each in turn to the CPU that would finish it first (optimal for
  // equal jobs). On equal CPUs it is (N / C) one_probe_s when C divides N, the issue's
  // reference. (A thread that migrates between CPUs, or a change of speed since the
  // reference ran, can beat it a little: ratio_vs_schedule below 1.)
  std::vector<double> finish(static_cast<std::size_t>(cores), 0.0);
  for (int k = 0; k < n; ++k) {
    std::size_t best = 0;
    for (std::size_t c = 1; c < finish.size(); ++c)
      if (finish[c] + one[c] < finish[best] + one[best]) best = c;
    finish[best] += one[best];
  }
  const double schedule = *std::max_element(finish.begin(), finish.end());
  const double share = static_cast<double>(n) / cores;
  st.counters["C"] = cores;
  st.counters["N"] = n;
  st.counters["one_probe_s"] = mean;
  st.counters["n_probes_s"] = many;
  st.counters["ratio"] = many / (share * mean);
  st.counters["ratio_vs_faster"] = many / (share * fastest);
  st.counters["ratio_vs_schedule"] = many / schedule;
}

BENCHMARK(BM_ProbeScaling)
    ->Args({1, 2})
    ->Args({2, 2})
    ->Args({2, 4})
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kSecond);

}  // namespace
