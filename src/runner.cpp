// The run loop of `polydem run` (runner.hpp).
#include "polydem/runner.hpp"

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <ostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "polydem/atomic_file.hpp"
#include "polydem/checkpoint.hpp"
#include "polydem/contact_table.hpp"
#include "polydem/crash_report.hpp"
#include "polydem/energy_log.hpp"
#include "polydem/input_error.hpp"
#include "polydem/run_control.hpp"
#include "polydem/state_hash.hpp"
#include "polydem/version.hpp"
#include "polydem/vtk_writer.hpp"

#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

namespace polydem {

namespace fs = std::filesystem;

namespace {

std::string num(double v) { return fmt::format("{}", v); }  // shortest round-trip form

std::string scene_stem(const Scene& s) {
  std::string stem = fs::path(s.path).stem().string();
  return stem.empty() ? std::string("scene") : stem;
}

nlohmann::ordered_json run_json(const Scene& scene, const RunInfo& info, const World& w, const std::string& status,
                                const RunSummary* summary, int threads) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(as_json(info));
  j["status"] = status;
  j["scene"] = scene.path;
  j["grains"] = scene.grains.size();
  j["threads"] = threads;
  j["t_s"] = scene.t_s;
  j["dt"] = scene.settings.dt;
  j["dt_factor"] = scene.dt_factor;
  j["dt_critical"] = scene.dt_critical;
  j["steps_planned"] = scene.steps;
  j["steps"] = w.step_count;
  j["time"] = w.time;
  j["state_hash"] = hash_hex(state_hash(w));
  if (summary) j["wall_seconds"] = summary->wall_seconds;
  const Energies& e = w.energies;
  j["energies"] = {{"kinetic_translational", e.kinetic_translational},
                   {"kinetic_rotational", e.kinetic_rotational},
                   {"elastic_normal", e.elastic_normal},
                   {"elastic_tangential", e.elastic_tangential},
                   {"dissipated_damping", e.dissipated_damping},
                   {"dissipated_friction", e.dissipated_friction},
                   {"work_external", e.work_external}};
  j["scene_text"] = scene.text;
  return j;
}

void write_json(const std::string& path, const nlohmann::ordered_json& j) {
  write_file_atomic(path, j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

// Section "run" of the runner's checkpoints: which scene, and where the run started, so
// that --resume refuses another scene and keeps the output cadence of the original run.
struct RunSection {
  std::uint64_t scene_hash = 0;  ///< FNV-1a of the scene file's text
  std::uint64_t start = 0;       ///< step count when the run started
  std::uint64_t steps = 0;       ///< planned steps
};

std::uint64_t text_hash(const std::string& t) {
  Fnv1a f;
  f.add(t.data(), t.size());
  return f.h;
}

void write_run_checkpoint(const std::string& path, const World& w, const Scene& scene, std::uint64_t start) {
  Checkpoint c = make_checkpoint(w);
  BinWriter b;
  b.put<std::uint64_t>(text_hash(scene.text));
  b.put<std::uint64_t>(start);
  b.put<std::uint64_t>(scene.steps);
  c.sections["run"] = std::move(b.bytes);
  write_checkpoint(path, c);
}

RunSection read_run_section(const Checkpoint& c, const std::string& file) {
  const auto it = c.sections.find("run");
  if (it == c.sections.end()) throw InputError(file, 0, "run", "missing section (not written by polydem run)");
  BinReader r(it->second, file, "run");
  RunSection s;
  s.scene_hash = r.get<std::uint64_t>("scene_hash");
  s.start = r.get<std::uint64_t>("start");
  s.steps = r.get<std::uint64_t>("steps");
  r.expect_end();
  return s;
}

std::string checkpoint_path(const std::string& dir) { return (fs::path(dir) / kCheckpointFile).string(); }

const char* signal_name(int sig) { return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "signal"; }

RunSummary run_loop(World& w, const Scene& scene, const RunOptions& opt, std::ostream& log, std::uint64_t start);

}  // namespace

void check_output_dir(const std::string& dir, bool force) {
  std::error_code ec;
  const fs::path d(dir);
  if (fs::exists(d, ec) && !fs::is_directory(d, ec))
    throw InputError(dir, 0, "output", "exists and is not a directory");
  const fs::path rj = d / "run.json";
  if (!force && fs::exists(rj, ec))
    throw InputError(rj.string(), 0, "output",
                     "the output directory holds an earlier run; choose another -o DIR or pass --force to overwrite it");
}

RunInfo scene_run_info(const Scene& s, const std::string& command) {
  RunInfo info;
  info.command = command;
  info.seed = s.seed;
  auto& p = info.parameters;
  p.emplace_back("scene", s.path);
  p.emplace_back("simulation.dt", num(s.settings.dt));
  p.emplace_back("simulation.dt_factor", num(s.dt_factor));
  p.emplace_back("simulation.t_s", num(s.t_s));
  p.emplace_back("simulation.mean_free_mass", num(s.mean_free_mass));
  p.emplace_back("simulation.dt_critical", num(s.dt_critical));
  p.emplace_back("simulation.steps", std::to_string(s.steps));
  p.emplace_back("simulation.duration", num(s.duration));
  p.emplace_back("simulation.gravity", "[" + num(s.settings.gravity.x) + ", " + num(s.settings.gravity.y) + "]");
  p.emplace_back("simulation.contact_law", s.settings.contact_law);
  p.emplace_back("simulation.max_overlap_fraction", num(s.settings.max_overlap_fraction));
  p.emplace_back("simulation.skin", num(s.skin));
  p.emplace_back("simulation.threads", std::to_string(s.threads));
  for (std::size_t i = 0; i < s.materials.size(); ++i) {
    const Material& m = s.materials[i];
    const std::string k = "material[" + std::to_string(i) + "].";
    p.emplace_back(k + "name", m.name);
    p.emplace_back(k + "density", num(m.density));
    p.emplace_back(k + "kn", num(m.contact.kn));
    p.emplace_back(k + "kt", num(m.contact.kt));
    p.emplace_back(k + "mu", num(m.contact.mu));
    p.emplace_back(k + "gamma_n", num(m.contact.gamma_n));
    p.emplace_back(k + "gamma_t", num(m.contact.gamma_t));
  }
  if (s.sample.source != SampleSpec::Source::None) {
    const VoronoiOptions& o = s.sample.generator;
    if (s.sample.source == SampleSpec::Source::File) p.emplace_back("sample.file", s.sample.file);
    p.emplace_back("sample.nx", std::to_string(o.nx));
    p.emplace_back("sample.ny", std::to_string(o.ny));
    p.emplace_back("sample.width", num(o.width));
    p.emplace_back("sample.height", num(o.height));
    p.emplace_back("sample.seed", std::to_string(o.seed));
    p.emplace_back("sample.subcell", num(o.subcell));
    p.emplace_back("sample.shrink", num(o.shrink));
    p.emplace_back("sample.material", s.sample.material);
  }
  std::size_t counts[3] = {0, 0, 0};
  for (const GrainSpec& g : s.grains) ++counts[static_cast<int>(g.motion)];
  p.emplace_back("grains.free", std::to_string(counts[0]));
  p.emplace_back("grains.fixed", std::to_string(counts[1]));
  p.emplace_back("grains.prescribed", std::to_string(counts[2]));
  p.emplace_back("output.every", std::to_string(s.output.every));
  return info;
}

int apply_threads(const Scene& scene, const RunOptions& options) {
  const int n = options.threads >= 0 ? options.threads : scene.threads;
#ifdef POLYDEM_HAVE_OPENMP
  if (n > 0) omp_set_num_threads(n);
  return omp_get_max_threads();
#else
  (void)n;
  return 1;
#endif
}

namespace {
// Whether DIR/run.json says the run completed (false when it is missing or unreadable).
bool run_completed(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "run.json", std::ios::binary);
  if (!in) return false;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  const auto it = j.is_object() ? j.find("status") : j.end();
  return it != j.end() && it->is_string() && it->get<std::string>() == "completed";
}
}  // namespace

RunSummary run_scene(const Scene& scene, const RunOptions& options, std::ostream& log) {
  if (!options.resume) {
    check_output_dir(options.output_dir, options.force);
    World world = build_world(scene);
    return run_world(world, scene, options, log);
  }
  const std::string file = checkpoint_path(options.output_dir);
  const Checkpoint c = read_checkpoint(file);
  const RunSection rs = read_run_section(c, file);
  if (rs.scene_hash != text_hash(scene.text))
    throw InputError(file, 0, "run.scene_hash",
                     "the checkpoint was written by a run of another scene (or the scene file changed)");
  if (rs.steps != scene.steps)
    throw InputError(file, 0, "run.steps", "the checkpoint was written by a run of " + std::to_string(rs.steps) +
                                               " steps, the scene asks for " + std::to_string(scene.steps));
  World world = restore_world(c, file);
  if (world.step_count >= rs.start + scene.steps && run_completed(options.output_dir)) {
    // The final checkpoint of a completed run: nothing to continue, and nothing in DIR is
    // touched (its time series, run.json and frames stay those of the run). A final
    // checkpoint without "completed" in run.json (a signal in the last step, a kill
    // before run.json was written) goes on below: zero steps, and run.json completed.
    if (!options.quiet)
      log << "the run in " << options.output_dir << " is complete (step " << world.step_count
          << "): nothing to resume\n";
    RunSummary done;
    done.time = world.time;
    done.hash = state_hash(world);
    return done;
  }
  // The time series of the interrupted run are kept beside the new ones.
  for (const char* name : {"energy.csv", "contacts.csv"}) keep_before_resume(options.output_dir, name);
  if (!options.quiet)
    log << "resuming from " << file << " at step " << world.step_count << " (t = " << world.time << " s)\n";
  return run_loop(world, scene, options, log, rs.start);
}

RunSummary run_world(World& w, const Scene& scene, const RunOptions& opt, std::ostream& log) {
  return run_loop(w, scene, opt, log, w.step_count);
}

namespace {

RunSummary run_loop(World& w, const Scene& scene, const RunOptions& opt, std::ostream& log, std::uint64_t start) {
  const auto t0 = std::chrono::steady_clock::now();
  const int threads = apply_threads(scene, opt);
  const RunInfo info = scene_run_info(scene, opt.command);
  const std::string dir = opt.output_dir;
  fs::create_directories(dir);
  const std::string run_json_path = (fs::path(dir) / "run.json").string();
  write_json(run_json_path, run_json(scene, info, w, "running", nullptr, threads));

  if (!opt.quiet) {
    log << version_string() << "\n"
        << "scene " << scene.path << ": " << scene.grains.size() << " grains, " << scene.materials.size()
        << " material(s)\n"
        << fmt::format("t_s = {:.6g} s, dt = {:.6g} s (dt/t_s = {:.4g}, dt_crit = {:.6g} s), {} steps = {:.6g} s\n",
                       scene.t_s, scene.settings.dt, scene.dt_factor, scene.dt_critical, scene.steps, scene.duration)
        << "output every " << scene.output.every << " steps into " << dir << " (" << threads << " thread(s))\n";
  }

  const std::string stem = scene_stem(scene);
  std::unique_ptr<VtkOutput> vtk;
  std::unique_ptr<EnergyLog> energy;
  std::unique_ptr<ContactTable> contacts;
  if (scene.output.vtk) vtk = std::make_unique<VtkOutput>(dir, stem, info);
  if (scene.output.energy) energy = std::make_unique<EnergyLog>((fs::path(dir) / "energy.csv").string(), info);
  if (scene.output.contacts)
    contacts = std::make_unique<ContactTable>((fs::path(dir) / "contacts.csv").string(), info);

  RunSummary sum;
  auto output = [&](bool with_contacts) {
    if (vtk) vtk->write(w, with_contacts);
    if (energy) {
      energy->append(w);
      energy->flush();
    }
    if (contacts && with_contacts) {
      contacts->append(w);
      contacts->flush();
    }
    ++sum.frames;
  };

  // Cadences count from `start`, the step the run began at (not the resume point), so
  // a resumed run writes the same frames and checkpoints as an uninterrupted one.
  const std::uint64_t every = std::max<std::uint64_t>(1, scene.output.every);
  const std::uint64_t first = w.step_count;
  const std::uint64_t last = start + scene.steps;
  const std::uint64_t progress_every = std::max<std::uint64_t>(1, scene.steps / 10);
  const std::string ckpt = checkpoint_path(dir);
  CheckpointSchedule schedule(opt.checkpoint_every);
  Progress progress("polydem run", static_cast<double>(scene.steps), opt.quiet, std::cerr);
  try {
    w.refresh_energies();
    if (first == start) output(false);  // initial state: no contact records exist before the first step
    for (std::uint64_t s = first + 1; s <= last; ++s) {
      const bool out = (s - start) % every == 0 || s == last;
      if (out) w.record_contacts = true;
      w.step();
      if (out) output(true);
      if (opt.stop_after_steps > 0 && s == opt.stop_after_steps) {  // simulated SIGKILL
        sum.killed = true;
        break;
      }
      if (stop_requested()) {
        sum.stop_signal = stop_signal();
        break;
      }
      if (s != last && schedule.due(s - start)) write_run_checkpoint(ckpt, w, scene, start);
      progress.update(static_cast<double>(s - start));
      if (!opt.quiet && (s - start) % progress_every == 0 && s != last)
        log << fmt::format("  step {} / {}  t = {:.6g} s  contacts {}\n", s - start, scene.steps, w.time,
                           w.pairs.active_count());
    }
    // Final checkpoint: always on a stop; at the end when checkpoints were asked for
    // (so a completed run can be extended). None after a (simulated) SIGKILL.
    if (sum.stop_signal || (!sum.killed && opt.checkpoint_every > 0)) write_run_checkpoint(ckpt, w, scene, start);
  } catch (const SimulationError& e) {
    nlohmann::ordered_json j = run_json(scene, info, w, "failed", nullptr, threads);
    // For diagnosis: the state at the failing step, as a checkpoint and a VTK snapshot
    // (grains and contacts), beside run.json (crash_report.hpp; best effort).
    CrashReport report;
    try {  // make_checkpoint too is best effort: the SimulationError must reach run.json
      report = write_crash_report(dir, make_checkpoint(w), w, info);
    } catch (const std::exception& x) {
      report.failure = x.what();
    }
    j["error"] = nlohmann::ordered_json::parse(crash_error_json(e, report));
    if (energy) energy->close();
    if (contacts) contacts->close();
    write_json(run_json_path, j);
    throw;
  }
  if (energy) energy->close();
  if (contacts) contacts->close();

  sum.steps = w.step_count - first;
  sum.time = w.time;
  sum.hash = state_hash(w);
  sum.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (sum.killed) return sum;  // as after SIGKILL: run.json stays "running"
  if (sum.stop_signal) {
    progress.finish();
    nlohmann::ordered_json j = run_json(scene, info, w, "interrupted", &sum, threads);
    j["signal"] = signal_name(sum.stop_signal);
    j["checkpoint"] = ckpt;
    write_json(run_json_path, j);
    if (!opt.quiet)
      log << fmt::format("interrupted by {} at step {} (t = {:.6g} s): checkpoint {}; continue with --resume\n",
                         signal_name(sum.stop_signal), w.step_count, w.time, ckpt);
    return sum;
  }
  progress.finish();
  write_json(run_json_path, run_json(scene, info, w, "completed", &sum, threads));
  if (!opt.quiet)
    log << fmt::format("done: {} steps, t = {:.6g} s, {} frames, {:.3g} s wall\n", sum.steps, sum.time, sum.frames,
                       sum.wall_seconds);
  return sum;
}

}  // namespace

}  // namespace polydem
