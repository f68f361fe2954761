// `polydem sweep EXP -o DIR`: the stress-space sweep of the paper's Fig. 3 (sweep.hpp,
// docs/experiments.md "Sweep", docs/scaling.md). A grid of states (p, q/p) x samples;
// each unit (sample k, p, q/p) prepares its state, runs the load-unload probes plus the
// null probe, analyses them and writes DIR/units/<k>_<p>_<qp>/{summary.json,
// envelope.csv, paths.csv, state.ckpt} atomically (summary.json last: it marks the unit
// finished). Preparation: isotropic compression to p (cached per (sample, p) as
// DIR/states/<k>_<p>_<hash>.ckpt and always restored through the checkpoint encoding, so
// a unit's bytes do not depend on whether the cache existed), then one ramp to q at
// constant p. A state that finds no equilibrium is above the failure surface: status
// "failed", no probes. Finished units whose summary matches the experiment are skipped,
// so an interrupted sweep resumes where it stopped. Units run on --jobs threads, and
// only u % K == I runs for --task-index I --task-count K (or Slurm array variables, or
// the MPI rank/size under mpirun). When every unit is present, DIR/sweep.csv and
// DIR/sweep_summary.json are written (also with --merge alone).
#include <atomic>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#ifdef POLYDEM_HAVE_MPI
#include <mpi.h>
#endif
#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

#include "experiment_cli.hpp"
#include "probe_cli.hpp"
#include "polydem/atomic_file.hpp"
#include "polydem/crash_report.hpp"
#include "polydem/input_error.hpp"
#include "polydem/probe.hpp"
#include "polydem/run_control.hpp"
#include "polydem/simulation_error.hpp"
#include "polydem/specimen_checkpoint.hpp"
#include "polydem/state_hash.hpp"
#include "polydem/sweep.hpp"

namespace {

using namespace polydem;
namespace fs = std::filesystem;

struct SweepOptions : cli::ExperimentOptions {
  int jobs = 0;
  int task_index = -1;
  int task_count = 0;
  bool merge = false;
  int stop_after_units = 0;
};

std::string canonical_command(const SweepUnit& u) { return "polydem sweep (unit " + u.name + ")"; }

nlohmann::json unit_json(const SweepUnit& u, const ExperimentConfig& c) {
  // No grid position: extending the grid keeps finished units valid.
  return {{"sample", u.sample},     {"seed", experiment_run_info(c, "").seed},
          {"p_over_p0", u.p_over_p0}, {"q_over_p", u.q_over_p},
          {"name", u.name},         {"directions", c.probes.directions}};
}

bool unit_done(const std::string& dir, const SweepUnit& u, const ExperimentConfig& c) {
  std::ifstream in(dir + "/units/" + u.name + "/summary.json", std::ios::binary);
  if (!in) return false;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    return j.value("unit", nlohmann::json()) == unit_json(u, c) &&
           j.value("parameters", nlohmann::json()) == cli::run_info_json(c)["parameters"];
  } catch (const std::exception&) {
    return false;
  }
}

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : s) h = (h ^ ch) * 1099511628211ull;
  return h;
}

/// The isotropic state at p of sample u.sample, from the cache or computed (and cached).
/// Always returned through the checkpoint encoding. Null when no equilibrium.
std::unique_ptr<Specimen> isotropic_state(const std::string& dir, const SweepUnit& u, const ExperimentConfig& c,
                                          double p, std::string& reason) {
  static std::mutex map_mutex;
  static std::map<std::string, std::unique_ptr<std::mutex>> key_mutex;
  const std::string file = fmt::format("{}/states/{}_{:.6g}_{:016x}.ckpt", dir, u.sample, u.p_over_p0,
                                       fnv1a(cli::run_info_json(c)["parameters"].dump()));
  std::mutex* m;
  {
    std::lock_guard<std::mutex> g(map_mutex);
    auto& slot = key_mutex[file];
    if (!slot) slot = std::make_unique<std::mutex>();
    m = slot.get();
  }
  std::lock_guard<std::mutex> g(*m);
  if (fs::exists(file)) {
    try {
      return restore_specimen(read_checkpoint(file), c, file);
    } catch (const std::exception&) {
      // damaged or being replaced: recompute (deterministic, same bytes)
    }
  }
  auto spec = make_specimen(c);
  std::vector<SegmentResult> res;
  try {
    if (run_path(*spec, c, {StressPoint{p, p}}, {}, &res) != StressPath::Event::Finished) {
      reason = "isotropic compression to p found no equilibrium: " + (res.empty() ? std::string() : res.back().reason);
      return nullptr;
    }
  } catch (const SimulationError&) {
    rethrow_with_specimen(std::move(spec));  // for the unit's crash files
  }
  const Checkpoint ck = make_specimen_checkpoint(*spec);
  fs::create_directories(dir + "/states");
  write_checkpoint(file, ck);
  return restore_specimen(ck, c, file);
}

void run_unit(const std::string& dir, const SweepUnit& u, const ExperimentConfig& c, int probe_jobs) {
  const std::string udir = dir + "/units/" + u.name;
  fs::create_directories(udir);
  const double p = u.p_over_p0 * c.p0;
  std::string reason;
  std::unique_ptr<Specimen> base;
  nlohmann::json j, error;
  std::vector<ProbeOutcome> out;
  ProbeOutcome null;
  // A SimulationError anywhere in the unit (preparing the state or in a probe) is a
  // failed unit, as a state without equilibrium is; the unit directory keeps the
  // diagnosis (crash_report.hpp) and summary.json the error.
  try {
    base = isotropic_state(dir, u, c, p, reason);
    if (base && u.q_over_p > 0.0) {
      std::vector<SegmentResult> res;
      if (run_path(*base, c, {StressPoint::from_pq(p, u.q_over_p * p)}, {}, &res) != StressPath::Event::Finished) {
        reason = "raising q at constant p found no equilibrium: " + (res.empty() ? std::string() : res.back().reason);
        base.reset();
      }
    }
    if (base) {
      write_checkpoint(udir + "/state.ckpt", make_specimen_checkpoint(*base));
      const double pb = 0.5 * (base->membrane->sigma1 + base->membrane->sigma3);
      out = run_probes(*base, c, probe_directions(c.probes.directions), c.probes.amplitude_over_p * pb, probe_jobs,
                       &null);
    }
  } catch (const SimulationError& e) {
    reason = std::string("simulation error: ") + e.what();
    const CrashReport r = write_crash_report(udir, e, base.get(), experiment_run_info(c, canonical_command(u)));
    error = nlohmann::json::parse(crash_error_json(e, r));
    base.reset();
  }
  if (!base) {
    j = cli::run_info_json(c);
    j["status"] = "failed";
    j["failure_reason"] = reason;
    j["p"] = p;  // the target state
    j["q"] = u.q_over_p * p;
    j["q_over_p"] = u.q_over_p;
    j["seed"] = experiment_run_info(c, "").seed;
    j["directions"] = c.probes.directions;
    j["probes_completed"] = 0;
    if (!error.is_null()) j["error"] = error;
  } else {
    cli::write_probe_files(udir, experiment_run_info(c, canonical_command(u)), out);
    j = cli::probe_summary(c, *base, out);
    j["status"] = "ok";
    j["state_hash"] = hash_hex(state_hash(base->world));
    if (c.probes.drift_correction)
      j["drift_of_null_probe"] = {{"load_end", {null.raw_deps.x, null.raw_deps.y}},
                                  {"unload_end", {null.raw_deps_p.x, null.raw_deps_p.y}}};
  }
  j["command"] = canonical_command(u);
  j["unit"] = unit_json(u, c);
  write_file_atomic(udir + "/summary.json", j.dump(2) + "\n");
}

struct MpiSession {
  bool active = false;
  int rank = 0, size = 1;
  MpiSession() {
#ifndef POLYDEM_HAVE_MPI
    if (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE"))
      std::cerr << "polydem: warning: launched under mpirun but built without MPI: every rank runs every unit "
                   "(use --task-index/--task-count or rebuild with MPI)\n";
#else
    if (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE")) {
      int provided = 0;
      MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
      active = true;
      MPI_Comm_rank(MPI_COMM_WORLD, &rank);
      MPI_Comm_size(MPI_COMM_WORLD, &size);
    }
#endif
  }
  void barrier() {
#ifdef POLYDEM_HAVE_MPI
    if (active) MPI_Barrier(MPI_COMM_WORLD);
#endif
  }
  [[noreturn]] void abort(int code) {
#ifdef POLYDEM_HAVE_MPI
    if (active) MPI_Abort(MPI_COMM_WORLD, code);
#endif
    std::exit(code);
  }
  ~MpiSession() {
#ifdef POLYDEM_HAVE_MPI
    if (active) MPI_Finalize();
#endif
  }
};

int env_int(const char* name, int def) {
  const char* v = std::getenv(name);
  if (!v || !*v) return def;
  try {
    return std::stoi(v);
  } catch (const std::exception&) {
    throw InputError("(environment)", 0, name, std::string("expected an integer, got \"") + v + "\"");
  }
}

int run_sweep(const SweepOptions& o, MpiSession& mpi) {
  const ExperimentConfig cfg = load_experiment(o.file);
  const std::vector<SweepUnit> units = sweep_units(cfg);
  std::vector<ExperimentConfig> cfgs;
  for (int k = 0; k < cfg.sweep.samples; ++k) cfgs.push_back(sample_config(cfg, k));

  if (o.merge) {
    const MergeReport r = merge_sweep(cfg, o.output);
    if (!r.written)
      throw InputError(o.output, 0, "--merge",
                       fmt::format("sweep incomplete: {} of {} units finished", r.present, r.units));
    if (!o.quiet) std::cout << fmt::format("merged {} units: {}/sweep.csv, sweep_summary.json\n", r.units, o.output);
    return cli::kExitOk;
  }

  // Which units are ours.
  int ti = 0, tc = 1;
  if (o.task_count > 0 || o.task_index >= 0) {
    if (o.task_count <= 0 || o.task_index < 0 || o.task_index >= o.task_count)
      throw InputError("(command line)", 0, "--task-index", "give --task-index I and --task-count K with 0 <= I < K");
    ti = o.task_index, tc = o.task_count;
  } else if (mpi.active) {
    ti = mpi.rank, tc = mpi.size;
  } else if (std::getenv("SLURM_ARRAY_TASK_COUNT") && std::getenv("SLURM_ARRAY_TASK_ID")) {
    tc = env_int("SLURM_ARRAY_TASK_COUNT", 1);
    ti = env_int("SLURM_ARRAY_TASK_ID", 0) - env_int("SLURM_ARRAY_TASK_MIN", 0);
    if (tc < 1 || ti < 0 || ti >= tc)
      throw InputError("(environment)", 0, "SLURM_ARRAY_TASK_ID",
                       "needs an array --array=0-(K-1) (task id - min in [0, count))");
  }
  // Nothing is written before the options and the environment are checked (a merge of a
  // directory without units refuses it without making it). SIGINT/SIGTERM: running units
  // are abandoned at their next step (Interrupted, run_control.hpp), finished ones are
  // kept; rerunning the same command resumes. The handlers are in place once DIR/units
  // exists.
  install_stop_handlers();
  fs::create_directories(o.output + "/units");
  std::vector<const SweepUnit*> todo;
  std::size_t mine = 0;
  for (const SweepUnit& u : units)
    if (unit_in_task(u.index, ti, tc)) {
      ++mine;
      if (o.force || !unit_done(o.output, u, cfgs[u.sample])) todo.push_back(&u);
    }
  int jobs = o.jobs;
  if (jobs <= 0) jobs = std::max(1, cli::default_jobs() / std::max(1, mpi.active ? env_int("OMPI_COMM_WORLD_LOCAL_SIZE", 1) : 1));
  const int requested = jobs;
  jobs = std::max(1, std::min<int>(jobs, static_cast<int>(todo.size())));
  // Fewer units than threads: the spare threads run probes of a unit side by side
  // (run_probes' results do not depend on its thread count).
  const int probe_jobs = std::max(1, requested / jobs);
  if (!o.quiet)
    std::cout << fmt::format("sweep: {} units, task {}/{}: {} units, {} already finished, {} to run on {} threads\n",
                             units.size(), ti, tc, mine, mine - todo.size(), todo.size(), jobs);

  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex io;
  std::exception_ptr error;
  const std::size_t limit = o.stop_after_units > 0 ? static_cast<std::size_t>(o.stop_after_units) : todo.size();
  auto worker = [&] {
#ifdef POLYDEM_HAVE_OPENMP
    omp_set_num_threads(o.threads > 0 ? o.threads : (jobs > 1 || probe_jobs > 1 ? 1 : omp_get_max_threads()));
#endif
    while (!stop && !stop_requested()) {
      const std::size_t i = next++;
      if (i >= todo.size() || i >= limit) return;
      const SweepUnit& u = *todo[i];
      try {
        const auto t0 = std::chrono::steady_clock::now();
        run_unit(o.output, u, cfgs[u.sample], probe_jobs);
        if (!o.quiet) {
          std::lock_guard<std::mutex> g(io);
          std::cout << fmt::format("unit {} ({}) done in {:.1f} s\n", u.index, u.name,
                                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
      } catch (...) {
        std::lock_guard<std::mutex> g(io);
        if (!error) error = std::current_exception();
        stop = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < jobs; ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  if (stop_requested()) {
    std::cerr << fmt::format("polydem: interrupted by signal {}; finished units are kept in {}/units; rerun the same "
                             "command to resume\n",
                             stop_signal(), o.output)
              << std::flush;
    if (mpi.active && mpi.size > 1) mpi.abort(128 + stop_signal());
    return 128 + stop_signal();
  }
  if (error) std::rethrow_exception(error);
  if (limit < todo.size()) {
    if (!o.quiet) std::cout << fmt::format("stopped after {} units (--stop-after-units)\n", limit);
    std::cout.flush();
    if (mpi.active && mpi.size > 1) mpi.abort(cli::kExitKilled);  // the other ranks would wait at the barrier
    return cli::kExitKilled;
  }

  mpi.barrier();
  if (mpi.rank == 0) {
    const MergeReport r = merge_sweep(cfg, o.output);
    if (!o.quiet) {
      if (r.written) std::cout << fmt::format("all {} units finished: {}/sweep.csv, sweep_summary.json\n", r.units, o.output);
      else std::cout << fmt::format("{} of {} units finished; merge when all tasks are done (--merge)\n", r.present, r.units);
    }
  }
  return cli::kExitOk;
}

cli::RegisterCommand reg{{"sweep", "Stress-space sweep: probes at a grid of states x samples (paper Fig. 3)",
                          [](CLI::App& sub) {
  auto o = std::make_shared<SweepOptions>();
  cli::add_experiment_options(sub, *o);
  sub.get_option("--force")->description("Rerun the units of this task that are already finished");
  sub.get_option("--output")->description("Sweep directory (created; an existing one is resumed)");
  sub.add_option("-j,--jobs", o->jobs, "Units run side by side (default: one per core, per MPI rank on a node)")
      ->check(CLI::Range(0, 4096));
  sub.add_option("--task-index", o->task_index, "Run only units u with u % task-count == task-index")
      ->check(CLI::Range(0, 1 << 20));
  sub.add_option("--task-count", o->task_count, "Number of tasks the sweep is split into")->check(CLI::Range(1, 1 << 20));
  sub.add_flag("--merge", o->merge, "Only merge finished units into sweep.csv and sweep_summary.json");
  sub.add_option("--stop-after-units", o->stop_after_units, "Testing: stop after N units, as if killed (exit 137)")
      ->check(CLI::Range(1, 1 << 30))
      ->group("");
  return cli::Runner([o] {
    MpiSession mpi;
    try {
      return run_sweep(*o, mpi);
    } catch (const std::exception& e) {
      if (mpi.active && mpi.size > 1) {
        std::cerr << "polydem: error (rank " << mpi.rank << "): " << e.what() << "\n";
        mpi.abort(dynamic_cast<const InputError*>(&e) ? cli::kExitBadInput : 1);
      }
      throw;
    }
  });
}}};

}  // namespace
