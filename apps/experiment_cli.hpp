#pragma once
// Shared pieces of the experiment sub-commands (prepare, biaxial, probe, ...).
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "probe_cli.hpp"
#include <fmt/format.h>

#include "polydem/atomic_file.hpp"
#include "polydem/checkpoint.hpp"
#include "polydem/crash_report.hpp"
#include "polydem/experiment.hpp"
#include "polydem/parallel_units.hpp"
#include "polydem/run_control.hpp"
#include "polydem/runner.hpp"
#include "polydem/specimen_checkpoint.hpp"
#include "polydem/state_hash.hpp"

namespace polydem::cli {

struct ExperimentOptions {
  std::string file;
  std::string output;
  int threads = -1;
  bool quiet = false;
  bool force = false;
};

inline void add_experiment_options(CLI::App& sub, ExperimentOptions& o) {
  sub.add_option("experiment", o.file, "Experiment file (.toml, docs/experiments.md)")->required();
  sub.add_option("-o,--output", o.output, "Output directory")->required();
  sub.add_option("--threads", o.threads, "OpenMP threads inside the simulation (0 = runtime default)")
      ->check(CLI::Range(0, 4096));
  sub.add_flag("-q,--quiet", o.quiet, "No progress output");
  sub.add_flag("-f,--force", o.force, "Write into an output directory that holds an earlier run");
}

/// Validates the experiment and the output directory before anything is written.
inline ExperimentConfig open_experiment(const ExperimentOptions& o) {
  ExperimentConfig cfg = load_experiment(o.file);
  check_output_dir(o.output, o.force);
  std::filesystem::create_directories(o.output);
  return cfg;
}

/// After a SimulationError in an experiment command: the diagnosis of the specimen that
/// failed (the one the error carries, e.g. a probe's copy, else `current`) goes into
/// `dir` (crash_report.hpp) and DIR/run.json records status "failed" and the error.
inline void record_crash(const std::string& dir, const ExperimentConfig& cfg, const Specimen* current,
                         const SimulationError& e) {
  const CrashReport r = write_crash_report(dir, e, current, experiment_run_info(cfg, command_line()));
  nlohmann::json j = run_info_json(cfg);
  j["status"] = "failed";
  j["error"] = nlohmann::json::parse(crash_error_json(e, r));
  write_file_atomic(dir + "/run.json", j.dump(2) + "\n");
}

/// Runs the body of an experiment command (after its output directory was checked);
/// a SimulationError leaves the diagnosis (record_crash) and propagates: main.cpp
/// prints it and exits with code 3.
inline int with_crash_report(const std::string& dir, const ExperimentConfig& cfg,
                             const std::unique_ptr<Specimen>& current, const std::function<int()>& body) {
  try {
    return body();
  } catch (const SimulationError& e) {
    record_crash(dir, cfg, current.get(), e);
    throw;
  }
}

// --- checkpoints, resume and stops (docs/checkpoint.md) -------------------------------------

/// --checkpoint-every N, --resume and the hidden --stop-after-steps of the commands that
/// follow one stress path step by step (path, biaxial).
struct CheckpointOptions {
  std::uint64_t checkpoint_every = 0;
  bool resume = false;
  std::uint64_t stop_after_steps = 0;
};

inline void add_checkpoint_options(CLI::App& sub, CheckpointOptions& o) {
  sub.add_option("--checkpoint-every", o.checkpoint_every, "Write DIR/checkpoint.bin every N steps")
      ->check(unsigned_integer());
  sub.add_flag("--resume", o.resume, "Continue from DIR/checkpoint.bin");
  sub.add_option("--stop-after-steps", o.stop_after_steps)
      ->check(unsigned_integer())
      ->group("");  // testing: behave as if killed
}

/// Identifies the experiment file in checkpoints and unit files: FNV-1a of its text.
inline std::string experiment_hash(const ExperimentConfig& cfg) {
  Fnv1a f;
  f.add(cfg.scene.text.data(), cfg.scene.text.size());
  return hash_hex(f.h);
}

/// A new run: DIR checked (check_output_dir) and created, and an earlier run's checkpoint
/// `needed` removed. A resumed one: `needed` (the checkpoint) must exist, unless it is
/// empty.
inline void open_resumable_output(const ExperimentOptions& o, bool resume, const std::string& needed) {
  if (!resume) {
    check_output_dir(o.output, o.force);
    std::filesystem::create_directories(o.output);
    // A checkpoint of the run this one replaces (--force) must not be resumed later.
    if (!needed.empty()) {
      std::filesystem::remove(needed);
      std::filesystem::remove(needed + ".prev");
    }
  } else if (!needed.empty() && !std::filesystem::exists(needed)) {
    throw InputError(needed, 0, "resume", "no checkpoint to resume from");
  }
  std::filesystem::create_directories(o.output);
}

/// Reads the checkpoint of a resumed run; refuses one written for another experiment file.
inline Checkpoint read_resume_checkpoint(const std::string& file, const ExperimentConfig& cfg) {
  Checkpoint c = read_checkpoint(file);
  const auto ex = c.sections.find("experiment");
  if (ex == c.sections.end() || ex->second != experiment_hash(cfg))
    throw InputError(file, 0, "experiment", "the checkpoint was written for another experiment file");
  return c;
}

/// Start of a long experiment command: SIGINT/SIGTERM handlers installed, then DIR/run.json
/// with status "running" (so a run.json present means a signal now ends the run cleanly).
inline void start_stoppable(const std::string& dir, const ExperimentConfig& cfg) {
  install_stop_handlers();
  nlohmann::json j = run_info_json(cfg);
  j["status"] = "running";
  write_file_atomic(dir + "/run.json", j.dump(2) + "\n");
}

/// After every step of a stepped command: the periodic checkpoint, the simulated kill of
/// --stop-after-steps, and the clean stop on SIGINT/SIGTERM (a final checkpoint). Returns
/// the exit code (128 + signal) when the run must end now.
inline std::optional<int> after_step(const CheckpointOptions& o, std::uint64_t step, std::uint64_t steps_this_run,
                                     const std::function<void()>& save) {
  if (o.checkpoint_every && step % o.checkpoint_every == 0) save();
  if (o.stop_after_steps && steps_this_run == o.stop_after_steps) std::_Exit(kExitKilled);
  if (stop_requested()) {
    save();
    return 128 + stop_signal();
  }
  return std::nullopt;
}

/// Ends a command stopped by SIGINT/SIGTERM: DIR/run.json with status "interrupted" (plus
/// `extra`), how to continue on stderr; returns 128 + signal.
inline int record_interrupted(const std::string& dir, const ExperimentConfig& cfg, const nlohmann::json& extra,
                              const std::string& how_to_resume) {
  nlohmann::json j = run_info_json(cfg);
  j["status"] = "interrupted";
  j["signal"] = stop_signal();
  for (const auto& [k, v] : extra.items()) j[k] = v;
  write_file_atomic(dir + "/run.json", j.dump(2) + "\n");
  std::cerr << fmt::format("polydem: interrupted by signal {}; {}\n", stop_signal(), how_to_resume) << std::flush;
  return 128 + stop_signal();
}

/// Finished units of a resumable probe or reload run: DIR/units/NNN.ckpt, one per unit,
/// in the checkpoint format (checksummed, written atomically) with the sections "key"
/// (experiment, directions, amplitude and base state of the run) and "unit" (the unit's
/// result, bit-exact). A file that is damaged or has another key is not loaded (the unit
/// runs again). `stop_after_units` > 0 (testing): exit 137 right after that many units
/// were saved, as if killed.
template <class T>
UnitStore<T> file_unit_store(const std::string& dir, const std::string& key,
                             std::function<std::string(const T&)> encode,
                             std::function<T(const std::string&, const std::string&)> decode,
                             std::uint64_t stop_after_units) {
  std::filesystem::create_directories(dir);
  auto file = [dir](std::size_t k) { return fmt::format("{}/{:04}.ckpt", dir, k); };
  auto saved = std::make_shared<std::atomic<std::uint64_t>>(0);
  UnitStore<T> s;
  s.load = [file, key, decode](std::size_t k, T& out) {
    const std::string f = file(k);
    if (!std::filesystem::exists(f)) return false;
    try {
      const Checkpoint c = read_checkpoint(f);
      const auto kk = c.sections.find("key"), u = c.sections.find("unit");
      if (kk == c.sections.end() || kk->second != key || u == c.sections.end()) return false;
      out = decode(u->second, f);
      return true;
    } catch (const InputError&) {
      return false;
    }
  };
  s.save = [file, key, encode, saved, stop_after_units](std::size_t k, const T& v) {
    Checkpoint c;
    c.sections["key"] = key;
    c.sections["unit"] = encode(v);
    write_checkpoint(file(k), c);
    if (stop_after_units && ++*saved == stop_after_units) std::_Exit(kExitKilled);
  };
  return s;
}

/// The key of the units of a probe or reload run from `base`.
inline std::string units_key(const ExperimentConfig& cfg, const Specimen& base, std::size_t units, double amplitude) {
  return fmt::format("{} {} {:a} {}", experiment_hash(cfg), units, amplitude, hash_hex(state_hash(base.world)));
}

/// --resume and the hidden --stop-after-units of the commands made of independent units
/// run from one base state (probe, reload).
inline void add_unit_resume_options(CLI::App& sub, bool& resume, std::uint64_t& stop_after_units) {
  sub.add_flag("--resume", resume,
               "Continue an interrupted run in DIR: keep its base state (state.ckpt) and finished units (units/), "
               "run only the missing units");
  sub.add_option("--stop-after-units", stop_after_units, "Testing: exit 137 after N units, as if killed")
      ->check(CLI::Range(1, 1 << 30))
      ->group("");
}

/// The specimen of `--from` (none for an empty name), read and checked against the
/// experiment (check_specimen_physics) before anything is written into DIR: a damaged or
/// foreign file must cost an earlier run in DIR neither its units nor its run.json. None
/// either when a resumed run has its base state in DIR (unit_base_state reads that one):
/// the first run read the file, which may be gone since.
inline std::unique_ptr<Specimen> read_from_specimen(const ExperimentOptions& o, bool resume, const std::string& file,
                                                    const ExperimentConfig& cfg) {
  if (file.empty() || (resume && std::filesystem::exists(o.output + "/state.ckpt"))) return nullptr;
  std::unique_ptr<Specimen> s = restore_specimen(read_checkpoint(file), cfg, file);
  check_specimen_physics(*s, cfg, file);
  return s;
}

/// Output directory of a unit command: a new run checks DIR (check_output_dir) and drops
/// the units of an earlier run (--force); --resume keeps them.
inline void open_unit_output(const ExperimentOptions& o, bool resume) {
  if (!resume) {
    check_output_dir(o.output, o.force);
    std::filesystem::remove_all(o.output + "/units");
  }
  std::filesystem::create_directories(o.output);
}

/// The base state of a unit command. Resumed (and DIR/state.ckpt present): read from
/// state.ckpt, which must belong to this experiment; `extra` receives the JSON the first
/// run stored with it. Otherwise `make()` computes it (filling `extra` if it likes) and
/// it is saved as DIR/state.ckpt (sections "experiment" and "extra" beside the specimen).
/// Either way the state is returned through the checkpoint encoding, so the results do
/// not depend on whether the run was resumed.
inline std::unique_ptr<Specimen> unit_base_state(const ExperimentOptions& o, bool resume, const ExperimentConfig& cfg,
                                                 nlohmann::json* extra,
                                                 const std::function<std::unique_ptr<Specimen>()>& make) {
  const std::string f = o.output + "/state.ckpt";
  if (resume && std::filesystem::exists(f)) {
    const Checkpoint c = read_resume_checkpoint(f, cfg);
    const auto e = c.sections.find("extra");
    if (extra && e != c.sections.end()) *extra = nlohmann::json::parse(e->second);
    return restore_specimen(c, cfg, f);
  }
  const std::unique_ptr<Specimen> b = make();
  Checkpoint c = make_specimen_checkpoint(*b);
  c.sections["experiment"] = experiment_hash(cfg);
  if (extra && !extra->is_null()) c.sections["extra"] = extra->dump();
  write_checkpoint(f, c);
  return restore_specimen(decode_checkpoint(encode_checkpoint(c), f), cfg, f);
}

/// A unit command stopped by SIGINT/SIGTERM: the finished units stay in DIR/units.
inline int record_unit_interruption(const std::string& dir, const ExperimentConfig& cfg) {
  std::size_t n = 0;
  if (std::filesystem::exists(dir + "/units"))
    for (const auto& e : std::filesystem::directory_iterator(dir + "/units")) n += e.path().extension() == ".ckpt";
  return record_interrupted(dir, cfg, {{"units_finished", n}},
                            fmt::format("{} finished units kept in {}/units; continue with the same command and --resume",
                                        n, dir));
}

}  // namespace polydem::cli
