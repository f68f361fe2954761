// `polydem reload EXP -o DIR`: load-unload-reload test (paper Figs. 4-5, model.md §7.5;
// docs/experiments.md, "Load-unload-reload"). Prepares isotropic p0, loads axially (constant
// sigma3) to (p0 + q1, q1), unloads along the same line by delta p (or starts from --from),
// saves that state as DIR/state.ckpt, reloads it in N directions + 45 degrees (in parallel,
// one simulation per core), runs the yield-point detector on every curve and writes
// DIR/reload.csv, DIR/contours.csv, DIR/summary.json.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiment_cli.hpp"
#include "polydem/atomic_file.hpp"
#include "polydem/reload.hpp"
#include "probe_cli.hpp"
#include "polydem/run_control.hpp"
#include "polydem/specimen_checkpoint.hpp"
#include "polydem/state_hash.hpp"

namespace {

using namespace polydem;
constexpr double kDeg = 180.0 / std::numbers::pi;

nlohmann::json measures_brief(const Measures& m) {
  return {{"p", m.p}, {"q", m.q}, {"eps_v", m.eps.volumetric}, {"eps_gamma", m.eps.deviatoric},
          {"unbalanced", m.unbalanced}, {"contacts", m.contacts}};
}

nlohmann::json yield_json(const YieldPoint& y) {
  auto fin = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json("inf"); };
  return {{"sharp", y.sharp},          {"stress_at_yield", y.stress_at_yield}, {"ratio", fin(y.ratio)},
          {"improvement", fin(y.improvement)}, {"slope_before", fin(y.slope_before)},
          {"slope_after", fin(y.slope_after)}};
}

struct ReloadOptions : cli::ExperimentOptions {
  std::string from;
  int jobs = 0;
  int directions = 0;
  bool resume = false;
  std::uint64_t stop_after_units = 0;
};

cli::RegisterCommand reg{{"reload", "Load-unload-reload test: reloads in N directions + 45 deg (paper Figs. 4-5)",
                          [](CLI::App& sub) {
  auto o = std::make_shared<ReloadOptions>();
  cli::add_experiment_options(sub, *o);
  sub.add_option("--from", o->from, "Start the reloads from this specimen checkpoint (state.ckpt of an earlier run)");
  sub.add_option("-j,--jobs", o->jobs, "Reloads run side by side (default: one per core)")->check(CLI::Range(0, 4096));
  sub.add_option("--directions", o->directions, "Override reload.directions")->check(CLI::Range(1, 360));
  cli::add_unit_resume_options(sub, o->resume, o->stop_after_units);
  return cli::Runner([o] {
    ExperimentConfig cfg = load_experiment(o->file);
    if (o->directions > 0) cfg.reload.directions = o->directions;
    std::unique_ptr<Specimen> given = cli::read_from_specimen(*o, o->resume, o->from, cfg);  // before DIR is touched
    cli::open_unit_output(*o, o->resume);
    std::unique_ptr<Specimen> base;
    return cli::with_crash_report(o->output, cfg, base, [&] {
      cli::start_stoppable(o->output, cfg);
      try {
        const auto wall0 = std::chrono::steady_clock::now();
        const double p0 = cfg.p0;
        const double q1 = cfg.reload.q_over_p * p0;
        const double dpu = cfg.reload.unload_over_p * p0;
        nlohmann::json states;
        base = cli::unit_base_state(*o, o->resume, cfg, &states, [&]() -> std::unique_ptr<Specimen> {
          if (given) return std::move(given);
          base = cli::prepare_state(cfg, 0.0, o->quiet);  // held by `base` for a crash report
          // Axial loading at constant sigma3 = p0 (dp = dq), then unloading along the same line.
          const StressPoint loaded = StressPoint::from_pq(p0 + q1, q1);
          const StressPoint start = StressPoint::from_pq(p0 + q1 - dpu, q1 - dpu);
          states["isotropic"] = measures_brief(measure(base->world, *base->membrane, base->gauge));
          std::vector<SegmentResult> res;
          if (run_path(*base, cfg, {loaded, start}, {}, &res) != StressPath::Event::Finished)
            throw SimulationError("load-unload to the reload state found no equilibrium: " + res.back().reason, {},
                                  base->world.time, base->world.step_count);
          states["loaded"] = measures_brief(res[0].measures);
          states["unloaded"] = measures_brief(res[1].measures);
          if (!o->quiet)
            std::cout << fmt::format("loaded to (p, q) = ({:.6g}, {:.6g}) Pa, unloaded to ({:.6g}, {:.6g}) Pa, {} steps\n",
                                     res[0].measures.p, res[0].measures.q, res[1].measures.p, res[1].measures.q,
                                     base->world.step_count);
          return std::move(base);
        });
        const double ps = 0.5 * (base->membrane->sigma1 + base->membrane->sigma3);
        const double qs = 0.5 * (base->membrane->sigma1 - base->membrane->sigma3);
        const int jobs = o->jobs > 0 ? o->jobs : cli::default_jobs();
        const double amplitude = cfg.reload.amplitude_over_p * p0;
        const double old_yield = std::sqrt(2.0) * dpu;  // |Delta sigma| of the old yield point along 45 deg
        const std::vector<double> thetas = reload_directions(cfg.reload.directions);
        if (!o->quiet)
          std::cout << fmt::format("running {} reloads of |Delta sigma| = {:.4g} Pa on {} threads\n", thetas.size(),
                                   amplitude, jobs);
        ReloadCurve null;
        const std::size_t units = thetas.size() + (cfg.reload.drift_correction ? 1 : 0);
        const UnitStore<ReloadCurve> store = cli::file_unit_store<ReloadCurve>(
            o->output + "/units", cli::units_key(cfg, *base, units, amplitude), encode_reload_curve, decode_reload_curve,
            o->stop_after_units);
        const std::vector<ReloadCurve> curves = run_reloads(*base, cfg, thetas, amplitude, jobs, &null, &store);

        const RunInfo info = experiment_run_info(cfg, cli::command_line());
        std::string csv = as_comment_header(info);
        csv += "theta_deg,step,dsigma_abs,dp,dq,deps_v,deps_gamma,deps_abs,time,raw_deps_v,raw_deps_gamma,unbalanced\n";
        for (const ReloadCurve& c : curves)
          for (const ReloadSample& r : c.samples)
            csv += fmt::format("{:.17g},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n",
                               c.theta * kDeg, r.index, r.dsigma, r.dp, r.dq, r.deps_v, r.deps_gamma,
                               std::hypot(r.deps_v, r.deps_gamma), r.time, r.raw_deps_v, r.raw_deps_gamma, r.unbalanced);
        write_file_atomic(o->output + "/reload.csv", csv);

        // Contours of equal |Delta sigma|: 6 equally spaced levels up to the amplitude and the
        // old yield level sqrt(2) delta p.
        std::vector<double> levels;
        for (int k = 1; k <= 6; ++k) levels.push_back(amplitude * k / 6.0);
        if (old_yield < amplitude) levels.insert(std::upper_bound(levels.begin(), levels.end(), old_yield), old_yield);
        std::string con = as_comment_header(info);
        con += "level,dsigma_abs,theta_deg,deps_v,deps_gamma\n";
        for (std::size_t l = 0; l < levels.size(); ++l)
          for (const ReloadCurve& c : curves) {
            if (!c.ok) continue;
            std::vector<double> s, ev, eg;
            for (const ReloadSample& r : c.samples) {
              s.push_back(r.dsigma);
              ev.push_back(r.deps_v);
              eg.push_back(r.deps_gamma);
            }
            if (const auto e = strain_at_level(s, ev, eg, levels[l]))
              con += fmt::format("{},{:.17g},{:.17g},{:.17g},{:.17g}\n", l, levels[l], c.theta * kDeg, e->x, e->y);
          }
        write_file_atomic(o->output + "/contours.csv", con);

        nlohmann::json j = cli::run_info_json(cfg);
        j["p0"] = p0;
        j["q1"] = q1;
        j["delta_p"] = dpu;
        j["start"] = {{"p", ps}, {"q", qs}};
        j["old_yield_point"] = {{"p", p0 + q1}, {"q", q1}, {"dsigma_abs_along_45", old_yield}};
        if (!states.empty()) j["states"] = states;
        j["amplitude"] = amplitude;
        j["ramp_time"] = cfg.reload.ramp_over_t0 * cfg.t0;
        j["samples"] = cfg.reload.samples;
        j["detector_from_dsigma_abs"] = cfg.reload.detect_from_over_p * p0;
        j["detector_input"] = "primary: |Delta sigma| vs |Delta eps|; along: |Delta sigma| vs Delta eps . (cos theta, sin theta)";
        j["seed"] = info.seed;
        j["state_hash"] = hash_hex(state_hash(base->world));
        j["jobs"] = jobs;
        j["contour_levels"] = levels;
        nlohmann::json dirs = nlohmann::json::array();
        std::vector<double> sharp_dirs;
        bool sharp45 = false;
        for (const ReloadCurve& c : curves) {
          nlohmann::json d;
          d["theta"] = c.theta;
          d["theta_deg"] = c.theta * kDeg;
          d["ok"] = c.ok;
          if (!c.ok) d["reason"] = c.reason;
          d["steps"] = c.steps;
          d["max_dsigma_abs"] = c.samples.empty() ? 0.0 : c.samples.back().dsigma;
          d["passes_old_yield"] = std::abs(c.theta - std::numbers::pi / 4) < 1e-12 && !c.samples.empty() &&
                                  c.samples.back().dsigma > old_yield;
          if (!c.samples.empty())
            d["final_deps"] = {c.samples.back().deps_v, c.samples.back().deps_gamma};
          const YieldInput in = yield_input(c, cfg.reload.detect_from_over_p * p0);
          try {
            const YieldPoint y = detect_yield(in.stress, in.strain_abs);
            nlohmann::json yj = yield_json(y);
            for (auto& [k, v] : yj.items()) d[k] = v;
            d["yield_p"] = ps + y.stress_at_yield * std::cos(c.theta);
            d["yield_q"] = qs + y.stress_at_yield * std::sin(c.theta);
            d["stress_at_yield_over_old"] = y.stress_at_yield / old_yield;
            if (c.ok && y.sharp) {
              sharp_dirs.push_back(c.theta * kDeg);
              if (std::abs(c.theta - std::numbers::pi / 4) < 1e-12) sharp45 = true;
            }
            d["along"] = yield_json(detect_yield(in.stress, in.strain_along));
          } catch (const std::invalid_argument& e) {
            d["sharp"] = false;
            d["detector_error"] = e.what();
          }
          dirs.push_back(d);
        }
        j["directions"] = dirs;
        j["sharp_directions_deg"] = sharp_dirs;
        j["sharp_at_45"] = sharp45;
        j["sharp_elsewhere"] = static_cast<int>(sharp_dirs.size()) - (sharp45 ? 1 : 0);
        if (cfg.reload.drift_correction && !null.samples.empty())
          j["drift_of_null_reload"] = {null.samples.back().raw_deps_v, null.samples.back().raw_deps_gamma};
        j["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        write_file_atomic(o->output + "/summary.json", j.dump(2) + "\n");
        write_file_atomic(o->output + "/run.json", j.dump(2) + "\n");
        if (!o->quiet) {
          for (const nlohmann::json& d : dirs)
            std::cout << fmt::format("theta = {:6.1f} deg: {} s_b = {:.4g} Pa, ratio = {}, improvement = {}\n",
                                     d["theta_deg"].get<double>(), d.value("sharp", false) ? "SHARP " : "smooth",
                                     d.value("stress_at_yield", NAN), d.contains("ratio") ? d["ratio"].dump() : "n/a",
                                     d.contains("improvement") ? d["improvement"].dump() : "n/a");
          std::cout << fmt::format("old yield point along 45 deg at |Delta sigma| = {:.4g} Pa; sharp at 45: {}, elsewhere: {}\n",
                                   old_yield, sharp45 ? "yes" : "no", j["sharp_elsewhere"].get<int>());
        }
        return cli::kExitOk;
      } catch (const Interrupted&) {
        return cli::record_unit_interruption(o->output, cfg);
      }
    });
  });
}}};

}  // namespace
