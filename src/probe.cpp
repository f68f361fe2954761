#include "polydem/probe.hpp"

#include <atomic>
#include <cmath>
#include <numbers>
#include <mutex>

#include "polydem/checkpoint.hpp"
#include "polydem/crash_report.hpp"
#include "polydem/measures.hpp"
#include "polydem/parallel_units.hpp"
#include "polydem/run_control.hpp"
#include "polydem/specimen_checkpoint.hpp"

namespace polydem {

std::vector<double> probe_directions(int n) {
  std::vector<double> t(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) t[static_cast<std::size_t>(k)] = 2.0 * std::numbers::pi * k / n;
  return t;
}

ProbeOutcome run_probe(const Specimen& base, const ExperimentConfig& cfg, double theta, double amplitude) {
  ProbeOutcome out;
  out.result.theta = theta;
  out.result.dsigma = amplitude;
  auto s = clone_specimen(base, cfg);
  World& w = s->world;
  MembraneLoad& load = *s->membrane;
  s->gauge.reset(w, load.membrane());  // strains from the base state
  const StressPoint sigma{load.sigma1, load.sigma3};
  const double dp = amplitude * std::cos(theta), dq = amplitude * std::sin(theta);
  const StressPoint loaded = StressPoint::from_pq(sigma.p() + dp, sigma.q() + dq);
  const double t_start = w.time;
  const std::uint64_t step_start = w.step_count;
  const double dt = w.dt();
  const auto ramp_steps = static_cast<std::uint64_t>(std::llround(cfg.t0 / dt));
  const auto relax_steps = static_cast<std::uint64_t>(std::llround(cfg.probes.relax_over_t0 * cfg.t0 / dt));
  const std::uint64_t every = std::max<std::uint64_t>(1, cfg.path.record_every);
  std::uint64_t gauge_membrane = load.built_at_step();
  try {
    for (int phase = 0; phase < 2; ++phase) {
      const StressPoint from = phase == 0 ? sigma : loaded;
      const StressPoint to = phase == 0 ? loaded : sigma;
      for (std::uint64_t k = 1; k <= ramp_steps + relax_steps; ++k) {
        // Linear ramp over t_0, then constant stress (model.md §7.1).
        const double f = ramp_steps ? std::min(1.0, static_cast<double>(k) / static_cast<double>(ramp_steps)) : 1.0;
        load.sigma1 = from.sigma1 + (to.sigma1 - from.sigma1) * f;
        load.sigma3 = from.sigma3 + (to.sigma3 - from.sigma3) * f;
        throw_if_stop_requested();
        w.step();
        if (load.built_at_step() != gauge_membrane) {
          s->gauge.rebase(w, load.membrane());
          gauge_membrane = load.built_at_step();
        }
        if (k % every == 0 || k == ramp_steps + relax_steps) {
          const Measures m = measure(w, load, s->gauge);
          out.path.push_back({phase, w.time - t_start, m.p - sigma.p(), m.q - sigma.q(), m.eps.volumetric,
                              m.eps.deviatoric});
          if (k == ramp_steps + relax_steps) {
            const Vec2 eps{m.eps.volumetric, m.eps.deviatoric};
            if (phase == 0) out.result.deps = eps;
            else out.result.deps_p = eps;
            out.unbalanced = m.unbalanced;
          }
        }
      }
    }
    out.ok = true;
  } catch (const SimulationError&) {
    // Unphysical (NaN, runaway overlap, a grain leaving the membrane): not a result of
    // the probe but a failed simulation; the command stops with the diagnosis of this copy.
    rethrow_with_specimen(std::move(s));
  }
  out.raw_deps = out.result.deps;
  out.raw_deps_p = out.result.deps_p;
  out.steps = w.step_count - step_start;
  return out;
}

std::vector<ProbeOutcome> run_probes(const Specimen& base, const ExperimentConfig& cfg, const std::vector<double>& thetas,
                                     double amplitude, int jobs, ProbeOutcome* null_out,
                                     const std::function<void(std::size_t, std::size_t)>& on_done,
                                     const UnitStore<ProbeOutcome>* store) {
  // Unit k < n is probe k; unit n is the null probe (amplitude 0) when correcting drift.
  const bool correct = cfg.probes.drift_correction;
  const std::size_t units = thetas.size() + (correct ? 1 : 0);
  std::vector<ProbeOutcome> all(units);
  std::atomic<std::size_t> done{0};
  std::mutex report;
  run_units(units, jobs, [&](std::size_t k) {
    load_or_run_unit(store, k, all[k], [&] {
      return k < thetas.size() ? run_probe(base, cfg, thetas[k], amplitude) : run_probe(base, cfg, 0.0, 0.0);
    });
    const std::size_t d = ++done;
    if (on_done) {
      const std::lock_guard<std::mutex> lock(report);
      on_done(d, units);
    }
  });
  std::vector<ProbeOutcome> out(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(thetas.size()));
  if (correct) {
    const ProbeOutcome& null = all.back();
    // Same schedule, same steps: the null probe's path samples line up with every probe's.
    for (ProbeOutcome& o : out) {
      o.result.deps = o.raw_deps - null.raw_deps;
      o.result.deps_p = o.raw_deps_p - null.raw_deps_p;
      for (std::size_t k = 0; k < o.path.size() && k < null.path.size(); ++k) {
        o.path[k].deps_v -= null.path[k].deps_v;
        o.path[k].deps_gamma -= null.path[k].deps_gamma;
      }
    }
    if (null_out) *null_out = null;
  }
  return out;
}

std::string encode_probe_outcome(const ProbeOutcome& o) {
  BinWriter b;
  b.put(o.result.theta);
  b.put(o.result.dsigma);
  b.put(o.result.deps);
  b.put(o.result.deps_p);
  b.put(o.raw_deps);
  b.put(o.raw_deps_p);
  b.put(o.unbalanced);
  b.put<std::uint8_t>(o.ok ? 1 : 0);
  b.put_string(o.reason);
  b.put(o.steps);
  b.put<std::uint64_t>(o.path.size());
  for (const ProbeSample& s : o.path) {
    b.put<std::int32_t>(s.phase);
    b.put(s.time);
    b.put(s.dp);
    b.put(s.dq);
    b.put(s.deps_v);
    b.put(s.deps_gamma);
  }
  return std::move(b.bytes);
}

ProbeOutcome decode_probe_outcome(const std::string& bytes, const std::string& file) {
  BinReader r(bytes, file, "probe");
  ProbeOutcome o;
  o.result.theta = r.get<double>("theta");
  o.result.dsigma = r.get<double>("dsigma");
  o.result.deps = r.get<Vec2>("deps");
  o.result.deps_p = r.get<Vec2>("deps_p");
  o.raw_deps = r.get<Vec2>("raw_deps");
  o.raw_deps_p = r.get<Vec2>("raw_deps_p");
  o.unbalanced = r.get<double>("unbalanced");
  o.ok = r.get<std::uint8_t>("ok") != 0;
  o.reason = r.get_string("reason");
  o.steps = r.get<std::uint64_t>("steps");
  const auto n = r.get<std::uint64_t>("path");
  if (n > r.remaining() / 44) r.fail("path", "truncated");
  o.path.resize(static_cast<std::size_t>(n));
  for (ProbeSample& s : o.path) {
    s.phase = r.get<std::int32_t>("phase");
    s.time = r.get<double>("time");
    s.dp = r.get<double>("dp");
    s.dq = r.get<double>("dq");
    s.deps_v = r.get<double>("deps_v");
    s.deps_gamma = r.get<double>("deps_gamma");
  }
  r.expect_end();
  return o;
}

}  // namespace polydem
