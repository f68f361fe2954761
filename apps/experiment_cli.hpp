#pragma once
// Shared pieces of the experiment sub-commands (prepare, biaxial, probe, ...).
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "probe_cli.hpp"
#include "polydem/atomic_file.hpp"
#include "polydem/crash_report.hpp"
#include "polydem/experiment.hpp"
#include "polydem/runner.hpp"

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

}  // namespace polydem::cli
