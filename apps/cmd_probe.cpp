// `polydem probe EXP -o DIR`: the paper's central experiment (Fig. 2). Prepares the state
// (isotropic p0, then q = q_over_p p0 at constant p) unless --from gives a specimen
// checkpoint, saves it as DIR/state.ckpt, runs the load-unload probes in N directions
// from that one state (in parallel, one simulation per core), and analyses them:
// DIR/envelope.csv (one row per direction), DIR/paths.csv (the stress-strain paths),
// DIR/summary.json (E, nu, alpha, yield and flow directions, hardening modulus, fit
// residuals, p, q, seed, every parameter).
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numbers>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiment_cli.hpp"
#include "probe_cli.hpp"
#include "polydem/atomic_file.hpp"
#include "polydem/probe.hpp"
#include "polydem/run_control.hpp"
#include "polydem/specimen_checkpoint.hpp"
#include "polydem/state_hash.hpp"

namespace polydem::cli {

std::unique_ptr<Specimen> prepare_state(const ExperimentConfig& cfg, double q_over_p, bool quiet) {
  auto spec = make_specimen(cfg);
  std::vector<SegmentResult> res;
  std::vector<StressPoint> targets = {StressPoint{cfg.p0, cfg.p0}};
  if (q_over_p > 0.0) targets.push_back(StressPoint::from_pq(cfg.p0, q_over_p * cfg.p0));
  try {
    if (run_path(*spec, cfg, targets, {}, &res) != StressPath::Event::Finished)
      throw SimulationError("preparing the state (p0, q/p = " + fmt::format("{:.3g}", q_over_p) +
                                ") found no equilibrium: " + res.back().reason,
                            {}, spec->world.time, spec->world.step_count);
  } catch (const SimulationError&) {
    rethrow_with_specimen(std::move(spec));  // the caller does not hold it yet: the diagnosis needs it
  }
  if (!quiet)
    std::cout << fmt::format("state prepared: p = {:.6g} Pa, q/p = {:.4g}, {} contacts, {} steps\n", res.back().measures.p,
                             res.back().measures.q / res.back().measures.p, res.back().measures.contacts,
                             spec->world.step_count);
  return spec;
}

nlohmann::json probe_summary(const ExperimentConfig& cfg, const Specimen& base, const std::vector<ProbeOutcome>& out) {
  std::vector<ProbeResult> ok;
  for (const ProbeOutcome& o : out)
    if (o.ok) ok.push_back(o.result);
  nlohmann::json j = run_info_json(cfg);
  const double p = 0.5 * (base.membrane->sigma1 + base.membrane->sigma3);
  const double q = 0.5 * (base.membrane->sigma1 - base.membrane->sigma3);
  j["p"] = p;
  j["q"] = q;
  j["q_over_p"] = q / p;
  j["seed"] = experiment_run_info(cfg, "").seed;
  j["directions"] = out.size();
  j["probes_completed"] = ok.size();
  j["amplitude"] = cfg.probes.amplitude_over_p * p;
  nlohmann::json failures = nlohmann::json::array();
  for (const ProbeOutcome& o : out)
    if (!o.ok) failures.push_back({{"theta_deg", o.result.theta * 180.0 / std::numbers::pi}, {"reason", o.reason}});
  j["failed_probes"] = failures;
  if (ok.size() >= 3) {
    const ElasticFit e = fit_elastic(ok);
    const PlasticFit pl = analyse_plastic(ok);
    const double deg = 180.0 / std::numbers::pi;
    j["E"] = e.E;
    j["nu"] = e.nu;
    j["alpha"] = e.alpha;
    j["elastic_residual_rms"] = e.residual_rms;
    j["elastic_residual_rel"] = e.residual_rel;
    auto angle = [&](double a) { return std::fmod(a * deg + 360.0, 360.0); };
    j["yield_direction_deg"] = angle(pl.phi);
    j["flow_direction_deg"] = angle(pl.psi);
    j["yield_direction_err_deg"] = pl.phi_err * deg;
    j["flow_direction_err_deg"] = pl.psi_err * deg;
    j["hardening_modulus"] = std::isfinite(pl.h) ? nlohmann::json(pl.h) : nlohmann::json("inf");
    j["hardening_modulus_err"] = pl.h_err;
    j["plastic_residual_rms"] = pl.residual_rms;
    j["plastic_residual_rel"] = pl.residual_rel;
    j["plastic_significant"] = pl.significant;
    j["non_associated"] = pl.non_associated;
    j["max_plastic_strain"] = pl.max_plastic;
  }
  return j;
}

void write_probe_files(const std::string& dir, const RunInfo& info, const std::vector<ProbeOutcome>& out) {
  const double deg = 180.0 / std::numbers::pi;
  std::string env = as_comment_header(info);
  env += "theta_deg,dsigma,dp,dq,deps_v,deps_gamma,deps_p_v,deps_p_gamma,deps_e_v,deps_e_gamma,raw_deps_v,"
         "raw_deps_gamma,raw_deps_p_v,raw_deps_p_gamma,unbalanced,ok,steps\n";
  std::string paths = as_comment_header(info);
  paths += "theta_deg,phase,time,dp,dq,deps_v,deps_gamma\n";
  for (const ProbeOutcome& o : out) {
    const ProbeResult& r = o.result;
    const Vec2 e = r.deps_e();
    env += fmt::format(
        "{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},"
        "{:.17g},{},{}\n",
        r.theta * deg, r.dsigma, r.dsigma * std::cos(r.theta), r.dsigma * std::sin(r.theta), r.deps.x, r.deps.y,
        r.deps_p.x, r.deps_p.y, e.x, e.y, o.raw_deps.x, o.raw_deps.y, o.raw_deps_p.x, o.raw_deps_p.y, o.unbalanced,
        o.ok ? 1 : 0, o.steps);
    for (const ProbeSample& s : o.path)
      paths += fmt::format("{:.17g},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", r.theta * deg, s.phase, s.time, s.dp,
                           s.dq, s.deps_v, s.deps_gamma);
  }
  write_file_atomic(dir + "/envelope.csv", env);
  write_file_atomic(dir + "/paths.csv", paths);
}

int default_jobs() { return std::max(1u, std::thread::hardware_concurrency()); }

}  // namespace polydem::cli

namespace {

using namespace polydem;

struct ProbeOptions : cli::ExperimentOptions {
  std::string from;
  int jobs = 0;
  int directions = 0;
  bool resume = false;
  std::uint64_t stop_after_units = 0;
};

cli::RegisterCommand reg{{"probe", "Load-unload probes in N directions from one state (paper Fig. 2)", [](CLI::App& sub) {
  auto o = std::make_shared<ProbeOptions>();
  cli::add_experiment_options(sub, *o);
  sub.add_option("--from", o->from, "Start from this specimen checkpoint (state.ckpt) instead of preparing the state");
  sub.add_option("-j,--jobs", o->jobs, "Probes run side by side (default: one per core)")->check(CLI::Range(0, 4096));
  sub.add_option("--directions", o->directions, "Override probes.directions")->check(CLI::Range(3, 3600));
  cli::add_unit_resume_options(sub, o->resume, o->stop_after_units);
  return cli::Runner([o] {
    ExperimentConfig cfg = load_experiment(o->file);
    if (o->directions > 0) cfg.probes.directions = o->directions;
    std::unique_ptr<Specimen> given = cli::read_from_specimen(*o, o->resume, o->from, cfg);  // before DIR is touched
    cli::open_unit_output(*o, o->resume);
    std::unique_ptr<Specimen> base;
    return cli::with_crash_report(o->output, cfg, base, [&] {
      const auto t0 = std::chrono::steady_clock::now();
      cli::start_stoppable(o->output, cfg);
      try {
        base = cli::unit_base_state(*o, o->resume, cfg, nullptr, [&] {
          return given ? std::move(given) : cli::prepare_state(cfg, cfg.probes.q_over_p, o->quiet);
        });
        const int jobs = o->jobs > 0 ? o->jobs : cli::default_jobs();
        const double p = 0.5 * (base->membrane->sigma1 + base->membrane->sigma3);
        const std::vector<double> thetas = probe_directions(cfg.probes.directions);
        if (!o->quiet)
          std::cout << fmt::format("running {} probes of |dsigma| = {:.3g} Pa on {} threads\n", thetas.size(),
                                   cfg.probes.amplitude_over_p * p, jobs);
        ProbeOutcome null;
        const std::size_t units = thetas.size() + (cfg.probes.drift_correction ? 1 : 0);
        Progress progress("probes", static_cast<double>(units), o->quiet, std::cerr);
        const UnitStore<ProbeOutcome> store = cli::file_unit_store<ProbeOutcome>(
            o->output + "/units", cli::units_key(cfg, *base, units, cfg.probes.amplitude_over_p * p),
            encode_probe_outcome, decode_probe_outcome, o->stop_after_units);
        const std::vector<ProbeOutcome> out =
            run_probes(*base, cfg, thetas, cfg.probes.amplitude_over_p * p, jobs, &null,
                       [&](std::size_t d, std::size_t) { progress.update(static_cast<double>(d)); }, &store);
        progress.finish();
        SpecimenSnapshots(o->output + "/vtk", experiment_run_info(cfg, cli::command_line())).write(*base);
        const RunInfo info = experiment_run_info(cfg, cli::command_line());
        cli::write_probe_files(o->output, info, out);
        nlohmann::json j = cli::probe_summary(cfg, *base, out);
        j["state_hash"] = hash_hex(state_hash(base->world));
        j["jobs"] = jobs;
        if (cfg.probes.drift_correction)
          j["drift_of_null_probe"] = {{"load_end", {null.raw_deps.x, null.raw_deps.y}},
                                      {"unload_end", {null.raw_deps_p.x, null.raw_deps_p.y}}};
        j["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        write_file_atomic(o->output + "/summary.json", j.dump(2) + "\n");
        write_file_atomic(o->output + "/run.json", j.dump(2) + "\n");
        std::cout << fmt::format(
            "E = {:.4g} Pa, nu = {:.4g}, alpha = {:.4g}, yield direction = {:.1f} deg, flow direction = {:.1f} deg, "
            "h = {}, probes completed: {}/{}\n",
            j.value("E", NAN), j.value("nu", NAN), j.value("alpha", NAN), j.value("yield_direction_deg", NAN),
            j.value("flow_direction_deg", NAN), j.contains("hardening_modulus") ? j["hardening_modulus"].dump() : "n/a",
            j["probes_completed"].get<int>(), thetas.size());
        return cli::kExitOk;
      } catch (const Interrupted&) {
        return cli::record_unit_interruption(o->output, cfg);
      }
    });
  });
}}};

}  // namespace
