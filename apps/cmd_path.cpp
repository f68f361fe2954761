// `polydem path EXP -o DIR [--checkpoint-every N] [--resume]`: a general stress-controlled
// path (table [path], docs/experiments.md): from the isotropic state p0 (or from zero),
// the applied (sigma1, sigma3) follows the listed points, each reached by a linear ramp
// over t_0 and held until equilibrium; a point without equilibrium is reported as
// failure. Writes DIR/path.csv (one row per point reached), DIR/measures.csv, DIR/run.json
// and VTK snapshots. With --checkpoint-every, DIR/checkpoint.bin holds the complete state
// (specimen, position on the path, rows so far); --resume continues from it, and the
// continuation is bit-identical to the uninterrupted run.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiment_cli.hpp"
#include "probe_cli.hpp"
#include "polydem/atomic_file.hpp"
#include "polydem/measures.hpp"
#include "polydem/run_control.hpp"
#include "polydem/specimen_checkpoint.hpp"
#include "polydem/state_hash.hpp"

namespace {

using namespace polydem;
namespace fs = std::filesystem;

struct PathOptions : cli::ExperimentOptions, cli::CheckpointOptions {};

std::string row(std::uint64_t k, const SegmentResult& r, const World& w) {
  const Measures& m = r.measures;
  return fmt::format("{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{:.17g}\n", k,
                     r.equilibrium ? 1 : 0, m.sigma1, m.sigma3, m.p, m.q, m.eps.volumetric, m.eps.deviatoric,
                     0.5 * (m.internal.yy + m.internal.xx), 0.5 * (m.internal.yy - m.internal.xx), w.step_count, w.time);
}

cli::RegisterCommand reg{{"path", "Follow a stress path in (p, q) or (sigma1, sigma3), with checkpoints", [](CLI::App& sub) {
  auto o = std::make_shared<PathOptions>();
  cli::add_experiment_options(sub, *o);
  cli::add_checkpoint_options(sub, *o);
  return cli::Runner([o] {
    ExperimentConfig cfg = load_experiment(o->file);
    if (cfg.path_spec.points.empty()) throw InputError(o->file, 0, "path", "the experiment has no [path] table");
    const std::string ckpt = o->output + "/checkpoint.bin";
    cli::open_resumable_output(*o, o->resume, ckpt);
    std::unique_ptr<Specimen> spec;
    return cli::with_crash_report(o->output, cfg, spec, [&] {
      const auto t0 = std::chrono::steady_clock::now();
      const RunInfo info = experiment_run_info(cfg, cli::command_line());
      const std::string header = as_comment_header(info) +
                                 "point,equilibrium,sigma1,sigma3,p,q,eps_v,eps_gamma,internal_p,internal_q,steps,time\n";
      std::optional<PathState> state;
      std::string rows;
      if (o->resume) {
        const Checkpoint c = cli::read_resume_checkpoint(ckpt, cfg);
        spec = restore_specimen(c, cfg, ckpt, &state);
        if (!state) throw InputError(ckpt, 0, "path", "the checkpoint holds no position on the path");
        rows = c.sections.at("path_rows");
        keep_before_resume(o->output, "measures.csv");  // polydem/atomic_file.hpp
      } else {
        spec = make_specimen(cfg);
        if (!cfg.path_spec.from_zero) {
          std::vector<SegmentResult> res;
          if (run_path(*spec, cfg, {StressPoint{cfg.p0, cfg.p0}}, {}, &res) != StressPath::Event::Finished)
            throw SimulationError("preparation found no equilibrium: " + res.back().reason, {}, spec->world.time,
                                  spec->world.step_count);
        }
        spec->gauge.reset(spec->world, spec->membrane->membrane());  // strains from the start of the path
      }
      MeasuresLog log(o->output + "/measures.csv", info);
      StressPath path(spec->world, *spec->membrane, spec->gauge, cfg.path_spec.points, cfg.path);
      if (state) path.state = *state;
      path.recorder = [&](const Measures& m, const PathState& st) { log.append(m, spec->world, st.segment, st.phase); };
      SpecimenSnapshots snaps(o->output + "/vtk", info);
      install_stop_handlers();
      Progress progress("path points", static_cast<double>(cfg.path_spec.points.size()), o->quiet, std::cerr);
      auto save = [&] {
        Checkpoint c = make_specimen_checkpoint(*spec, &path.state);
        c.sections["experiment"] = cli::experiment_hash(cfg);
        c.sections["path_rows"] = rows;
        write_checkpoint(ckpt, c);
      };
      std::string failure;
      std::uint64_t steps_this_run = 0;
      // A resumed path may already be finished (the final checkpoint): then there is no step
      // to make and no result to append (path.results() is empty).
      while (!path.finished()) {
        const std::uint64_t seg = path.state.segment;
        const StressPath::Event e = path.step();
        ++steps_this_run;
        if (e == StressPath::Event::SegmentDone || e == StressPath::Event::Finished || e == StressPath::Event::Failed) {
          rows += row(seg, path.results().back(), spec->world);
          snaps.write(*spec);
          progress.update(static_cast<double>(seg + 1));
        }
        if (e == StressPath::Event::Failed) {
          failure = path.results().back().reason;
          break;
        }
        if (e == StressPath::Event::Finished) break;
        if (const auto rc = cli::after_step(*o, spec->world.step_count, steps_this_run, save)) {
          log.close();
          return cli::record_interrupted(o->output, cfg, {{"points_reached", path.state.segment},
                                                          {"steps", spec->world.step_count}},
                                         "continue with the same command and --resume");
        }
      }
      progress.finish();
      log.close();
      write_file_atomic(o->output + "/path.csv", header + rows);
      if (o->checkpoint_every) save();
      nlohmann::json j = cli::run_info_json(cfg);
      j["status"] = failure.empty() ? "completed" : "failed";
      j["failure_reason"] = failure;
      j["points_reached"] = path.state.segment;
      j["steps"] = spec->world.step_count;
      j["state_hash"] = hash_hex(state_hash(spec->world));
      j["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      write_file_atomic(o->output + "/run.json", j.dump(2) + "\n");
      std::cout << "state hash: " << hash_hex(state_hash(spec->world)) << std::endl;
      return failure.empty() ? cli::kExitOk : cli::kExitSimulation;
    });
  });
}}};

}  // namespace
