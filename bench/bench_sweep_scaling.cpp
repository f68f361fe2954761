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
// Counters: one_probe_s (one probe, one thread), n_probes_s (N probes on C threads),
// ratio = n_probes_s / ((N / C) one_probe_s): 1 is perfect scaling, the target is <= 1.1.
#include <benchmark/benchmark.h>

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
void BM_ProbeScaling(benchmark::State& st) {
  const int cores = static_cast<int>(st.range(0));
  const int n = static_cast<int>(st.range(1));
  const Base& b = base();
  const double amplitude = b.cfg.probes.amplitude_over_p * b.cfg.p0;
  const std::vector<double> all = probe_directions(n);
  double one = 0.0, many = 0.0;
  for (auto _ : st) {
    auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(run_probes(*b.state, b.cfg, {all[0]}, amplitude, 1));
    one = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(run_probes(*b.state, b.cfg, all, amplitude, cores));
    many = seconds_since(t0);
    st.SetIterationTime(one + many);
  }
  st.counters["C"] = cores;
  st.counters["N"] = n;
  st.counters["one_probe_s"] = one;
  st.counters["n_probes_s"] = many;
  st.counters["ratio"] = many / (static_cast<double>(n) / cores * one);
}

BENCHMARK(BM_ProbeScaling)
    ->Args({1, 2})
    ->Args({2, 2})
    ->Args({2, 4})
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kSecond);

}  // namespace
