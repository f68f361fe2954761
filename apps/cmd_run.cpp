// `polydem run SCENE [-o DIR] [--threads N] [--quiet] [--force] [--checkpoint-every N]
// [--resume]`: load and validate the scene (nothing is written when it is bad), then run
// it (runner.hpp). Checkpoints, --resume and signals: docs/checkpoint.md.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "polydem/run_control.hpp"
#include "polydem/runner.hpp"
#include "polydem/scene.hpp"
#include "polydem/state_hash.hpp"

namespace {

struct Options {
  std::string scene;
  std::string output;
  int threads = -1;
  bool quiet = false;
  bool force = false;
  std::uint64_t checkpoint_every = 0;
  bool resume = false;
  std::uint64_t stop_after_steps = 0;
};

polydem::cli::RegisterCommand reg{{"run", "Run a scene file (TOML, docs/scene-format.md)", [](CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("scene", o->scene, "Scene file (.toml)")->required();
  sub.add_option("-o,--output", o->output, "Output directory (default: <scene name>-output in the current directory)");
  sub.add_option("--threads", o->threads, "OpenMP threads (overrides simulation.threads; 0 = runtime default)")
      ->check(CLI::Range(0, 4096));
  sub.add_flag("-q,--quiet", o->quiet, "Print only the final state hash");
  sub.add_flag("-f,--force", o->force, "Write into an output directory that holds an earlier run");
  sub.add_option("--checkpoint-every", o->checkpoint_every,
                 "Write DIR/checkpoint.bin every N steps and at the end (the previous one is kept as .prev)")
      ->check(polydem::cli::unsigned_integer());
  sub.add_flag("--resume", o->resume,
               "Continue the run in DIR from DIR/checkpoint.bin (same scene); the result is bit-identical to an "
               "uninterrupted run");
  // Testing only: stop after step K as if killed with SIGKILL (no final checkpoint), exit 137.
  sub.add_option("--stop-after-steps", o->stop_after_steps)->check(polydem::cli::unsigned_integer())->group("");
  return polydem::cli::Runner([o] {
    const polydem::Scene scene = polydem::load_scene(o->scene);  // validates everything first
    polydem::RunOptions ro;
    ro.output_dir = o->output.empty() ? std::filesystem::path(o->scene).stem().string() + "-output" : o->output;
    ro.threads = o->threads;
    ro.quiet = o->quiet;
    ro.force = o->force;
    ro.command = polydem::cli::command_line();
    ro.checkpoint_every = o->checkpoint_every;
    ro.resume = o->resume;
    ro.stop_after_steps = o->stop_after_steps;
    // SIGINT/SIGTERM end the run cleanly: final checkpoint, run.json "interrupted",
    // exit 128 + signal (130 / 143, the shell convention); a second signal kills.
    polydem::install_stop_handlers();
    const polydem::RunSummary s = polydem::run_scene(scene, ro, std::cout);
    if (s.killed) std::_Exit(polydem::cli::kExitKilled);
    if (s.stop_signal) {
      std::cout << "interrupted; state hash: " << polydem::hash_hex(s.hash) << std::endl;
      return 128 + s.stop_signal;
    }
    std::cout << "state hash: " << polydem::hash_hex(s.hash) << std::endl;
    return polydem::cli::kExitOk;
  });
}}};

}  // namespace
