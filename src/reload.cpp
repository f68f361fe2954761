#include "polydem/reload.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "polydem/checkpoint.hpp"
#include "polydem/crash_report.hpp"
#include "polydem/measures.hpp"
#include "polydem/parallel_units.hpp"
#include "polydem/run_control.hpp"
#include "polydem/specimen_checkpoint.hpp"

namespace polydem {

std::vector<double> reload_directions(int n) {
  std::vector<double> t;
  const double q45 = std::numbers::pi / 4.0;
  bool has45 = false;
  for (int k = 0; k < n; ++k) {
    const double th = 2.0 * std::numbers::pi * k / n;
    if (std::abs(th - q45) < 1e-12) has45 = true;
    t.push_back(th);
  }
  if (!has45) t.insert(std::upper_bound(t.begin(), t.end(), q45), q45);
  return t;
}

ReloadCurve run_reload(const Specimen& base, const ExperimentConfig& cfg, double theta, double amplitude) {
  ReloadCurve out;
  out.theta = theta;
  auto s = clone_specimen(base, cfg);
  World& w = s->world;
  MembraneLoad& load = *s->membrane;
  s->gauge.reset(w, load.membrane());  // strains from the reload start
  const StressPoint sigma{load.sigma1, load.sigma3};
  const double ct = std::cos(theta), st = std::sin(theta);
  const double t_start = w.time;
  const std::uint64_t step_start = w.step_count;
  const auto ramp_steps = std::max<std::uint64_t>(
      static_cast<std::uint64_t>(cfg.reload.samples),
      static_cast<std::uint64_t>(std::llround(cfg.reload.ramp_over_t0 * cfg.t0 / w.dt())));
  const auto n = static_cast<std::uint64_t>(cfg.reload.samples);
  out.samples.push_back({});  // the start: zero stress and strain increments
  std::uint64_t gauge_membrane = load.built_at_step();
  std::uint64_t next_sample = 1;
  try {
    for (std::uint64_t k = 1; k <= ramp_steps; ++k) {
      const double a = amplitude * static_cast<double>(k) / static_cast<double>(ramp_steps);
      const StressPoint now = StressPoint::from_pq(sigma.p() + a * ct, sigma.q() + a * st);
      load.sigma1 = now.sigma1;
      load.sigma3 = now.sigma3;
      throw_if_stop_requested();
      w.step();
      if (load.built_at_step() != gauge_membrane) {
        s->gauge.rebase(w, load.membrane());
        gauge_membrane = load.built_at_step();
      }
      // Sample i at step round(i ramp_steps / n): the same steps for every direction.
      if (k == (next_sample * ramp_steps + n / 2) / n) {
        const Measures m = measure(w, load, s->gauge);
        ReloadSample r;
        r.index = next_sample;
        r.time = w.time - t_start;
        r.dp = m.p - sigma.p();
        r.dq = m.q - sigma.q();
        r.dsigma = a;
        r.deps_v = r.raw_deps_v = m.eps.volumetric;
        r.deps_gamma = r.raw_deps_gamma = m.eps.deviatoric;
        r.unbalanced = m.unbalanced;
        out.samples.push_back(r);
        ++next_sample;
      }
    }
    out.ok = true;
  } catch (const SimulationError&) {
    rethrow_with_specimen(std::move(s));  // as for probes (probe.cpp): a failed simulation
  }
  out.steps = w.step_count - step_start;
  return out;
}

std::vector<ReloadCurve> run_reloads(const Specimen& base, const ExperimentConfig& cfg,
                                     const std::vector<double>& thetas, double amplitude, int jobs,
                                     ReloadCurve* null_out, const UnitStore<ReloadCurve>* store) {
  const bool correct = cfg.reload.drift_correction;
  const std::size_t units = thetas.size() + (correct ? 1 : 0);
  std::vector<ReloadCurve> all(units);
  run_units(units, jobs, [&](std::size_t k) {
    load_or_run_unit(store, k, all[k], [&] {
      return k < thetas.size() ? run_reload(base, cfg, thetas[k], amplitude) : run_reload(base, cfg, 0.0, 0.0);
    });
  });
  std::vector<ReloadCurve> out(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(thetas.size()));
  if (correct) {
    const ReloadCurve& null = all.back();
    for (ReloadCurve& c : out) {
      // Same schedule, same sample steps: sample k of the null reload is at the same time.
      for (std::size_t k = 0; k < c.samples.size() && k < null.samples.size(); ++k) {
        c.samples[k].deps_v -= null.samples[k].raw_deps_v;
        c.samples[k].deps_gamma -= null.samples[k].raw_deps_gamma;
      }
    }
    if (null_out) *null_out = null;
  }
  return out;
}

std::string encode_reload_curve(const ReloadCurve& c) {
  static_assert(sizeof(ReloadSample) == 10 * 8, "ReloadSample is written as its bytes (no padding)");
  BinWriter b;
  b.put(c.theta);
  b.put<std::uint8_t>(c.ok ? 1 : 0);
  b.put_string(c.reason);
  b.put(c.steps);
  b.put_vector(c.samples);
  return std::move(b.bytes);
}

ReloadCurve decode_reload_curve(const std::string& bytes, const std::string& file) {
  BinReader r(bytes, file, "reload");
  ReloadCurve c;
  c.theta = r.get<double>("theta");
  c.ok = r.get<std::uint8_t>("ok") != 0;
  c.reason = r.get_string("reason");
  c.steps = r.get<std::uint64_t>("steps");
  c.samples = r.get_vector<ReloadSample>("samples");
  r.expect_end();
  return c;
}

std::optional<Vec2> strain_at_level(std::span<const double> s, std::span<const double> ev,
                                    std::span<const double> eg, double level) {
  const std::size_t n = std::min({s.size(), ev.size(), eg.size()});
  if (n == 0 || !(level >= s[0]) || !(level <= s[n - 1])) return std::nullopt;
  if (n == 1) return Vec2{ev[0], eg[0]};
  // First segment [s_i, s_i+1] with level <= s_i+1.
  std::size_t i = 0;
  while (i + 2 < n && s[i + 1] < level) ++i;
  const double ds = s[i + 1] - s[i];
  const double f = ds > 0.0 ? (level - s[i]) / ds : 1.0;
  return Vec2{ev[i] + f * (ev[i + 1] - ev[i]), eg[i] + f * (eg[i + 1] - eg[i])};
}

YieldInput yield_input(const ReloadCurve& c, double min_stress) {
  YieldInput y;
  const double ct = std::cos(c.theta), st = std::sin(c.theta);
  for (const ReloadSample& r : c.samples) {
    if (!(r.dsigma > 0.0) || r.dsigma < min_stress) continue;
    if (!y.stress.empty() && !(r.dsigma > y.stress.back())) continue;
    y.stress.push_back(r.dsigma);
    y.strain_abs.push_back(std::hypot(r.deps_v, r.deps_gamma));
    y.strain_along.push_back(r.deps_v * ct + r.deps_gamma * st);
  }
  return y;
}

}  // namespace polydem
