// `polydem biaxial EXP -o DIR`: monotonic biaxial test (issue: membrane and loading).
// From the isotropic state p0, raise q in stages of dq (stress control) at constant p
// (or at constant sigma3) until a stage finds no equilibrium: the sample has failed.
// Writes DIR/biaxial.csv (one row per equilibrated stage), DIR/measures.csv (the whole
// path), DIR/run.json (peak q/p and every parameter).
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiment_cli.hpp"
#include "probe_cli.hpp"
#include "polydem/atomic_file.hpp"
#include "polydem/measures.hpp"
#include "polydem/run_control.hpp"
#include "polydem/state_hash.hpp"

namespace {

using namespace polydem;

cli::RegisterCommand reg{{"biaxial", "Monotonic biaxial test to failure (q/p and strains), from p0", [](CLI::App& sub) {
  auto o = std::make_shared<cli::ExperimentOptions>();
  cli::add_experiment_options(sub, *o);
  return cli::Runner([o] {
    const ExperimentConfig cfg = cli::open_experiment(*o);
    std::unique_ptr<Specimen> spec;
    return cli::with_crash_report(o->output, cfg, spec, [&] {
      const auto t0 = std::chrono::steady_clock::now();
      spec = make_specimen(cfg);
      const RunInfo info = experiment_run_info(cfg, cli::command_line());
      MeasuresLog log(o->output + "/measures.csv", info);
      std::uint64_t stage = 0;
      auto rec = [&](const Measures& m, const PathState& st) { log.append(m, spec->world, stage, st.phase); };

      // Preparation: isotropic compression to p0.
      std::vector<SegmentResult> res;
      if (run_path(*spec, cfg, {StressPoint{cfg.p0, cfg.p0}}, rec, &res) != StressPath::Event::Finished)
        throw SimulationError("preparation found no equilibrium: " + res.back().reason, {}, spec->world.time,
                              spec->world.step_count);
      // Strains of the biaxial test are measured from the isotropic state.
      spec->gauge.reset(spec->world, spec->membrane->membrane());

      std::string csv = as_comment_header(info);
      csv += "stage,q_over_p,p,q,sigma1,sigma3,eps_v,eps_gamma,internal_p,internal_q,contacts,sliding,steps,time\n";
      auto row = [&](std::uint64_t k, const Measures& m) {
        const double ip = 0.5 * (m.internal.yy + m.internal.xx), iq = 0.5 * (m.internal.yy - m.internal.xx);
        csv += fmt::format("{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{},{},{:.17g}\n", k,
                           m.q / m.p, m.p, m.q, m.sigma1, m.sigma3, m.eps.volumetric, m.eps.deviatoric, ip, iq,
                           m.contacts, m.sliding, spec->world.step_count, spec->world.time);
      };
      row(0, measure(spec->world, *spec->membrane, spec->gauge));  // the isotropic state: zero strain
      double peak = 0.0;
      std::string failure;
      const double p0 = cfg.p0;
      SpecimenSnapshots snaps(o->output + "/vtk", info);
      snaps.write(*spec);
      const double stages = std::floor(cfg.biaxial.max_q_over_p / cfg.biaxial.dq_over_p + 1e-9);
      Progress progress("biaxial stages", stages, o->quiet, std::cerr);
      for (stage = 1;; ++stage) {
        const double q = static_cast<double>(stage) * cfg.biaxial.dq_over_p * p0;
        const double p = cfg.biaxial.constant_p ? p0 : p0 + q;
        if (q / p > cfg.biaxial.max_q_over_p + 1e-12) break;
        const StressPoint target = StressPoint::from_pq(p, q);
        const auto e = run_path(*spec, cfg, {target}, rec, &res);
        if (e != StressPath::Event::Finished) {
          failure = res.back().reason;
          if (!o->quiet) std::cout << fmt::format("stage {}: q/p = {:.3f}: FAILED ({})\n", stage, q / p, failure);
          break;
        }
        peak = q / p;
        row(stage, res.back().measures);
        snaps.write(*spec);
        progress.update(static_cast<double>(stage));
        if (!o->quiet)
          std::cout << fmt::format("stage {}: q/p = {:.3f}: equilibrium, eps_gamma = {:.4e}, eps_v = {:.4e}\n", stage,
                                   q / p, res.back().measures.eps.deviatoric, res.back().measures.eps.volumetric);
      }
      progress.finish();
      log.close();
      write_file_atomic(o->output + "/biaxial.csv", csv);
      nlohmann::json j = cli::run_info_json(cfg);
      j["status"] = failure.empty() ? "no failure up to max_q_over_p" : "failed";
      j["peak_q_over_p"] = peak;
      j["failure_reason"] = failure;
      j["failed_at_q_over_p"] = failure.empty() ? nlohmann::json() : nlohmann::json(peak + cfg.biaxial.dq_over_p);
      j["steps"] = spec->world.step_count;
      j["state_hash"] = hash_hex(state_hash(spec->world));
      j["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      write_file_atomic(o->output + "/run.json", j.dump(2) + "\n");
      std::cout << fmt::format("peak q/p = {:.4f} (last stage in equilibrium)\n", peak);
      return cli::kExitOk;
    });
  });
}}};

}  // namespace
