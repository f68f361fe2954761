// `polydem biaxial EXP -o DIR [--checkpoint-every N] [--resume]`: monotonic biaxial test
// (issue: membrane and loading). From the isotropic state p0, raise q in stages of dq
// (stress control) at constant p (or at constant sigma3) until a stage finds no
// equilibrium: the sample has failed. Writes DIR/biaxial.csv (one row per equilibrated
// stage), DIR/measures.csv (the whole path), DIR/run.json (peak q/p and every parameter).
// Stage 0 is the preparation (isotropic compression to p0). With --checkpoint-every,
// DIR/checkpoint.bin holds the specimen, the position on the current stage, the stage
// index, the rows so far and the peak; --resume continues from it bit-identically
// (docs/checkpoint.md). SIGINT/SIGTERM: final checkpoint, run.json "interrupted", exit
// 128 + signal.
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>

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

struct BiaxialOptions : cli::ExperimentOptions, cli::CheckpointOptions {};

cli::RegisterCommand reg{{"biaxial", "Monotonic biaxial test to failure (q/p and strains), from p0", [](CLI::App& sub) {
  auto o = std::make_shared<BiaxialOptions>();
  cli::add_experiment_options(sub, *o);
  cli::add_checkpoint_options(sub, *o);
  return cli::Runner([o] {
    const ExperimentConfig cfg = load_experiment(o->file);
    const std::string ckpt = o->output + "/checkpoint.bin";
    cli::open_resumable_output(*o, o->resume, ckpt);
    std::unique_ptr<Specimen> spec;
    return cli::with_crash_report(o->output, cfg, spec, [&] {
      const auto t0 = std::chrono::steady_clock::now();
      const RunInfo info = experiment_run_info(cfg, cli::command_line());
      const std::string header =
          as_comment_header(info) +
          "stage,q_over_p,p,q,sigma1,sigma3,eps_v,eps_gamma,internal_p,internal_q,contacts,sliding,steps,time\n";
      std::uint64_t stage = 0;  // 0: the preparation
      double peak = 0.0;
      std::string rows;
      std::optional<PathState> state;
      if (o->resume) {
        const Checkpoint c = cli::read_resume_checkpoint(ckpt, cfg);
        spec = restore_specimen(c, cfg, ckpt, &state);
        const auto b = c.sections.find("biaxial");
        if (!state || b == c.sections.end())
          throw InputError(ckpt, 0, "biaxial", "the checkpoint holds no position in a biaxial test");
        BinReader r(b->second, ckpt, "biaxial");
        stage = r.get<std::uint64_t>("stage");
        peak = r.get<double>("peak");
        rows = r.get_string("rows");
        r.expect_end();
        keep_before_resume(o->output, "measures.csv");  // polydem/atomic_file.hpp
      } else {
        spec = make_specimen(cfg);
      }
      MeasuresLog log(o->output + "/measures.csv", info);
      auto rec = [&](const Measures& m, const PathState& st) { log.append(m, spec->world, stage, st.phase); };
      auto row = [&](std::uint64_t k, const Measures& m) {
        const double ip = 0.5 * (m.internal.yy + m.internal.xx), iq = 0.5 * (m.internal.yy - m.internal.xx);
        rows += fmt::format("{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{},{},{:.17g}\n",
                            k, m.q / m.p, m.p, m.q, m.sigma1, m.sigma3, m.eps.volumetric, m.eps.deviatoric, ip, iq,
                            m.contacts, m.sliding, spec->world.step_count, spec->world.time);
      };
      std::string failure;
      const double p0 = cfg.p0;
      SpecimenSnapshots snaps(o->output + "/vtk", info);
      const double stages = std::floor(cfg.biaxial.max_q_over_p / cfg.biaxial.dq_over_p + 1e-9);
      Progress progress("biaxial stages", stages, o->quiet, std::cerr);
      cli::start_stoppable(o->output, cfg);
      std::uint64_t steps_this_run = 0;
      for (;; ++stage) {
        // Stage 0: isotropic compression to p0; stage k: q = k dq p0.
        const double q = static_cast<double>(stage) * cfg.biaxial.dq_over_p * p0;
        const double p = cfg.biaxial.constant_p ? p0 : p0 + q;
        if (stage > 0 && q / p > cfg.biaxial.max_q_over_p + 1e-12) break;
        StressPath path(spec->world, *spec->membrane, spec->gauge,
                        {stage == 0 ? StressPoint{p0, p0} : StressPoint::from_pq(p, q)}, cfg.path);
        if (state) path.state = *state;  // the stage a resumed run was in
        state.reset();
        path.recorder = rec;
        auto save = [&] {
          Checkpoint c = make_specimen_checkpoint(*spec, &path.state);
          c.sections["experiment"] = cli::experiment_hash(cfg);
          BinWriter b;
          b.put(stage);
          b.put(peak);
          b.put_string(rows);
          c.sections["biaxial"] = std::move(b.bytes);
          write_checkpoint(ckpt, c);
        };
        StressPath::Event e = StressPath::Event::None;
        while (e != StressPath::Event::Finished && e != StressPath::Event::Failed) {
          e = path.step();
          ++steps_this_run;
          if (e == StressPath::Event::Finished || e == StressPath::Event::Failed) break;
          if (const auto rc = cli::after_step(*o, spec->world.step_count, steps_this_run, save)) {
            log.close();
            return cli::record_interrupted(o->output, cfg, {{"stage", stage}, {"peak_q_over_p", peak},
                                                            {"steps", spec->world.step_count}},
                                           "continue with the same command and --resume");
          }
        }
        const SegmentResult& res = path.results().back();
        if (stage == 0) {
          if (e != StressPath::Event::Finished)
            throw SimulationError("preparation found no equilibrium: " + res.reason, {}, spec->world.time,
                                  spec->world.step_count);
          // Strains of the biaxial test are measured from the isotropic state.
          spec->gauge.reset(spec->world, spec->membrane->membrane());
          row(0, measure(spec->world, *spec->membrane, spec->gauge));  // the isotropic state: zero strain
          snaps.write(*spec);
          continue;
        }
        if (e != StressPath::Event::Finished) {
          failure = res.reason;
          if (!o->quiet) std::cout << fmt::format("stage {}: q/p = {:.3f}: FAILED ({})\n", stage, q / p, failure);
          break;
        }
        peak = q / p;
        row(stage, res.measures);
        snaps.write(*spec);
        progress.update(static_cast<double>(stage));
        if (!o->quiet)
          std::cout << fmt::format("stage {}: q/p = {:.3f}: equilibrium, eps_gamma = {:.4e}, eps_v = {:.4e}\n", stage,
                                   q / p, res.measures.eps.deviatoric, res.measures.eps.volumetric);
      }
      progress.finish();
      log.close();
      write_file_atomic(o->output + "/biaxial.csv", header + rows);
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
