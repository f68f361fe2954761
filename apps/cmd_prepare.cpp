// `polydem prepare EXP -o DIR`: sample -> isotropic compression to p0 through the membrane
// -> equilibrium (model.md §7.1). Writes DIR/measures.csv and DIR/run.json.
#include <chrono>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "experiment_cli.hpp"
#include "probe_cli.hpp"
#include "polydem/atomic_file.hpp"
#include "polydem/measures.hpp"
#include "polydem/specimen_checkpoint.hpp"
#include "polydem/state_hash.hpp"

namespace polydem::cli {

nlohmann::json measures_json(const Measures& m) {
  return {{"p", m.p},
          {"q", m.q},
          {"sigma1", m.sigma1},
          {"sigma3", m.sigma3},
          {"area", m.area},
          {"boundary_stress", {{"xx", m.boundary.xx}, {"yy", m.boundary.yy}, {"xy", m.boundary.xy}}},
          {"internal_stress", {{"xx", m.internal.xx}, {"yy", m.internal.yy}, {"xy", m.internal.xy}}},
          {"eps_v", m.eps.volumetric},
          {"eps_gamma", m.eps.deviatoric},
          {"unbalanced", m.unbalanced},
          {"contacts", m.contacts},
          {"sliding", m.sliding}};
}

nlohmann::json run_info_json(const ExperimentConfig& cfg) {
  nlohmann::json j = nlohmann::json::parse(as_json(experiment_run_info(cfg, command_line())));
  return j;
}

}  // namespace polydem::cli

namespace {

using namespace polydem;

cli::RegisterCommand reg{{"prepare", "Prepare an isotropic equilibrium state (sample -> compression to p0)",
                          [](CLI::App& sub) {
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
      auto rec = [&](const Measures& m, const PathState& st) { log.append(m, spec->world, st.segment, st.phase); };
      SpecimenSnapshots snaps(o->output + "/vtk", info);
      snaps.write(*spec);
      std::vector<SegmentResult> res;
      const auto e = run_path(*spec, cfg, {StressPoint{cfg.p0, cfg.p0}}, rec, &res);
      snaps.write(*spec);
      write_checkpoint(o->output + "/state.ckpt", make_specimen_checkpoint(*spec));
      log.close();
      const Measures& m = res.back().measures;
      nlohmann::json j = cli::run_info_json(cfg);
      j["status"] = e == StressPath::Event::Finished ? "equilibrium" : "failed";
      if (e != StressPath::Event::Finished) j["reason"] = res.back().reason;
      j["final"] = cli::measures_json(m);
      j["steps"] = spec->world.step_count;
      j["time"] = spec->world.time;
      j["state_hash"] = hash_hex(state_hash(spec->world));
      j["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      write_file_atomic(o->output + "/run.json", j.dump(2) + "\n");
      if (!o->quiet)
        std::cout << "prepared: p = " << m.p << " Pa, internal stress (xx, yy, xy) = (" << m.internal.xx << ", "
                  << m.internal.yy << ", " << m.internal.xy << ") Pa, " << m.contacts << " contacts, "
                  << spec->world.step_count << " steps\n";
      std::cout << "state hash: " << hash_hex(state_hash(spec->world)) << std::endl;
      return e == StressPath::Event::Finished ? cli::kExitOk : cli::kExitSimulation;
    });
  });
}}};

}  // namespace
