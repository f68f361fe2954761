// Real SIGKILL at pseudo-random moments (issue 6 point 3): the `polydem` process is
// started, killed with SIGKILL after a delay drawn from a fixed seed, and restarted with
// the same command until it completes; its results must equal those of an uninterrupted
// run bit for bit, and after every kill each file in the output directory must be whole
// (checkpoints load, JSON parses, finished CSV files have complete rows).
//
// The restart command (docs/checkpoint.md "Restarting after a kill"): `sweep` is simply
// run again; `run` and `path` are run again with `--resume` when DIR/checkpoint.bin exists,
// and with `--force` when the kill came before the first checkpoint (then there is
// nothing to resume, and the directory holds only the killed run's run.json / partial
// series, which the tests below show is what `--force` replaces).
//
// Kills land in different phases because the delays are fractions of the measured
// duration of the uninterrupted run: early (before the first checkpoint), mid-run, and,
// with a checkpoint after every step, almost surely inside a checkpoint write. The
// assertions hold whatever the moment of the kill (no timing enters a pass/fail
// decision); the [ info ] lines say where each kill landed.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "experiment_support.hpp"
#include "file_util.hpp"
#include "process_support.hpp"
#include "polydem/checkpoint.hpp"
#include "polydem/input_error.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using polydem::test::slurp;
using Clock = std::chrono::steady_clock;

fs::path temp_dir(const std::string& name) { return polydem::test::fresh_dir("test_kill_resume_tmp", name); }

struct Outcome {
  bool killed = false;  ///< ended by our SIGKILL (false: it exited before the kill)
  int exit_code = -1;   ///< when it exited
  double seconds = 0.0;
};

/// Starts `polydem ARGS...` with stdout+stderr to `log`; when delay >= 0, sends SIGKILL
/// after `delay` seconds (unless it has exited by then); waits for the end.
Outcome launch(const std::vector<std::string>& args, const fs::path& log, double delay = -1.0) {
  const auto t0 = Clock::now();
  const pid_t pid = polydem::test::spawn_polydem(args, log);
  Outcome o;
  if (pid < 0) return o;
  int status = 0;
  if (delay >= 0.0) {
    // Poll so that a process that ends early is not waited on for the whole delay.
    const auto until = t0 + std::chrono::duration<double>(delay);
    while (Clock::now() < until) {
      if (waitpid(pid, &status, WNOHANG) == pid) {
        o.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        return o;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    kill(pid, SIGKILL);
  }
  waitpid(pid, &status, 0);
  o.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  o.killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return o;
}

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

std::vector<std::string> rows(const std::string& csv) { return polydem::test::csv_rows(csv); }

struct Integrity {
  int checkpoints = 0, json = 0, csv = 0, vtk = 0, partial = 0, temporary = 0;
};

/// After a kill, every file in `dir` is either whole or visibly unfinished by its name:
/// `*.partial` (a time series being streamed; its last row may be cut) and `*.tmp.PID`
/// (an atomic write that never reached its rename). Everything else must parse.
Integrity check_integrity(const fs::path& dir) {
  Integrity n;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string name = e.path().filename().string();
    SCOPED_TRACE(e.path().string());
    if (name.find(".tmp.") != std::string::npos) {
      ++n.temporary;
      continue;
    }
    if (ends_with(name, ".before-resume")) name = name.substr(0, name.size() - 14);
    if (ends_with(name, ".partial")) {
      ++n.partial;
      continue;
    }
    if (ends_with(name, ".prev")) name = name.substr(0, name.size() - 5);
    const std::string text = slurp(e.path());
    if (ends_with(name, ".bin") || ends_with(name, ".ckpt")) {
      EXPECT_NO_THROW(polydem::read_checkpoint(e.path().string()));
      ++n.checkpoints;
    } else if (ends_with(name, ".json")) {
      EXPECT_TRUE(nlohmann::json::accept(text)) << "JSON does not parse";
      ++n.json;
    } else if (ends_with(name, ".csv")) {
      EXPECT_TRUE(text.empty() || text.back() == '\n') << "last row cut";
      const std::vector<std::string> r = rows(text);
      for (const std::string& row : r)
        EXPECT_EQ(std::count(row.begin(), row.end(), ','), std::count(r[0].begin(), r[0].end(), ',')) << row;
      ++n.csv;
    } else if (ends_with(name, ".vtp") || ends_with(name, ".pvd")) {
      EXPECT_NE(text.find("</VTKFile>"), std::string::npos) << "unterminated XML";
      ++n.vtk;
    }
  }
  return n;
}

std::string hash_of(const fs::path& log) {
  std::smatch m;
  const std::string s = slurp(log);
  return std::regex_search(s, m, std::regex("state hash: ([0-9a-f]{16})")) ? m[1].str() : "";
}

/// `base` + `--resume` when a checkpoint exists, else + `--force` (killed before the first
/// checkpoint: nothing to resume).
std::vector<std::string> restart_args(const std::vector<std::string>& base, const fs::path& out) {
  std::vector<std::string> a = base;
  a.push_back(fs::exists(out / "checkpoint.bin") ? "--resume" : "--force");
  return a;
}

/// The same for the unit commands (probe, reload): `--resume` once DIR/state.ckpt, their
/// base state, exists; before it, nothing to resume.
std::vector<std::string> restart_units(const std::vector<std::string>& base, const fs::path& out) {
  std::vector<std::string> a = base;
  a.push_back(fs::exists(out / "state.ckpt") ? "--resume" : "--force");
  return a;
}

/// The JSON summary without what says how and when it was run.
nlohmann::json results_of(const fs::path& summary) {
  nlohmann::json j = nlohmann::json::parse(slurp(summary));
  for (const char* k : {"wall_seconds", "jobs", "run", "command", "resumed"}) j.erase(k);
  return j;
}

/// Kills `base` at `delays` (seconds from each start) in turn, restarting after each kill,
/// checks the files after every kill, then lets the last restart finish. Returns its log.
/// `restart(base, out)` gives the command of every start after the first.
///
/// The delays are fractions of an uninterrupted run timed under the host's load of that
/// moment; if the host speeds up, every start may finish before its kill, and the final
/// comparison would prove nothing. Then the whole sequence is run again from an empty
/// directory with delays half as long (at most kAttempts times): whether a kill lands
/// depends on timing, what is asserted after each does not.
using Restart = std::function<std::vector<std::string>(const std::vector<std::string>&, const fs::path&)>;
fs::path kill_and_restart(const std::vector<std::string>& base, const fs::path& out, const std::vector<double>& delays,
                          const Restart& restart, const std::string& label) {
  constexpr int kAttempts = 4;
  const fs::path dir = out.parent_path();
  const bool needs_resume_flag = static_cast<bool>(restart);
  int k = 0, landed = 0;
  auto args_now = [&] { return k == 0 || !needs_resume_flag ? base : restart(base, out); };
  double scale = 1.0;
  for (int attempt = 0; attempt < kAttempts && landed == 0; ++attempt, scale *= 0.5) {
    if (attempt > 0) {
      std::cout << "[ info ] " << label << ": no kill landed (the host got faster); again from an empty "
                << out.filename().string() << " with delays x" << scale << "\n";
      fs::remove_all(out);
      k = 0;
    }
    for (double d0 : delays) {
      const double d = d0 * scale;
      const bool had_ckpt = fs::exists(out / "checkpoint.bin") || fs::exists(out / "state.ckpt");
      const Outcome o = launch(args_now(), dir / (label + "_kill" + std::to_string(k) + ".log"), d);
      const Integrity n = fs::exists(out) ? check_integrity(out) : Integrity{};
      std::cout << "[ info ] " << label << " kill " << k << " after " << d
                << " s: " << (o.killed ? "killed" : "had exited (" + std::to_string(o.exit_code) + ")")
                << (!needs_resume_flag ? ""
                    : had_ckpt         ? ", started from a checkpoint"
                                       : ", started fresh")
                << "; files: " << n.checkpoints << " checkpoints, " << n.json << " json, " << n.csv << " csv, " << n.vtk
                << " vtk, " << n.partial << " partial, " << n.temporary << " temporary\n";
      if (!o.killed) {
        EXPECT_EQ(o.exit_code, 0) << "exited before the kill, but not cleanly";
      }
      landed += o.killed;
      ++k;
    }
  }
  // Without a kill that landed the comparison below would prove nothing.
  EXPECT_GT(landed, 0) << "no kill landed in " << kAttempts << " attempts";
  const fs::path log = dir / (label + "_final.log");
  const Outcome o = launch(args_now(), log);
  EXPECT_EQ(o.exit_code, 0) << slurp(log);
  return log;
}

/// Kill delays, as fractions [lo, hi) of the duration `full` of the uninterrupted command,
/// drawn from a fixed seed. Typical use: the first in [0, 0.1) (before the first checkpoint
/// or finished unit), the next ones where each restart has made progress (a checkpoint
/// every quarter of the run; finished sweep units) but cannot have finished.
std::vector<double> delays(std::uint64_t seed, double full, const std::vector<std::pair<double, double>>& ranges) {
  polydem::test::SplitMix rng(seed);
  std::vector<double> d;
  for (const auto& [lo, hi] : ranges) d.push_back(full * rng.uniform(lo, hi));
  return d;
}

double seconds_of(const std::vector<std::string>& args, const fs::path& log) {
  const Outcome o = launch(args, log);
  EXPECT_EQ(o.exit_code, 0) << slurp(log);
  return o.seconds;
}

/// The last rows of `part` must be the same rows of `full` (a resumed run's time series
/// starts at its resume point; docs/checkpoint.md).
void expect_tail_of(const std::string& full, const std::string& part, const std::string& what) {
  const std::vector<std::string> a = rows(full), b = rows(part);
  ASSERT_FALSE(b.empty()) << what;
  ASSERT_LE(b.size(), a.size()) << what;
  for (std::size_t i = 1; i < b.size(); ++i)  // b[0], a[0]: the column names
    EXPECT_EQ(b[b.size() - i], a[a.size() - i]) << what << ", row " << i << " from the end";
  EXPECT_EQ(b[0], a[0]) << what << ": columns";
}

// A scene that settles under strong gravity (the voronoi_settle example, as in
// Cli.ResumeAfterKillOrSignalGivesTheUninterruptedHash), 24000 steps.
std::string settle_scene(const fs::path& dir) {
  return polydem::test::edited_copy(fs::path(POLYDEM_SOURCE_DIR) / "examples" / "voronoi_settle.toml",
                                    {{"duration = 0.005", "steps = 24000"},
                                     {"gravity = [0.0, -9.81]", "gravity = [0.0, -2e4]"},
                                     {"every = 2000", "every = 3000"}},
                                    "", dir / "settle.toml");
}

}  // namespace

TEST(KillResume, RunKilledAtRandomMomentsEqualsUninterrupted) {
  const fs::path dir = temp_dir("run");
  const std::string scene = settle_scene(dir);
  auto cmd = [&](const fs::path& out, const std::string& every) {
    return std::vector<std::string>{"run", scene, "-q", "-o", out.string(), "--checkpoint-every", every};
  };
  const double full = seconds_of(cmd(dir / "full", "6000"), dir / "full.log");
  const std::string hash = hash_of(dir / "full.log");
  ASSERT_FALSE(hash.empty()) << slurp(dir / "full.log");

  // Kills at random moments, checkpoints every quarter of the run.
  const fs::path part = dir / "part";
  const fs::path log = kill_and_restart(cmd(part, "6000"), part, delays(20261212, full, {{0.0, 0.1}, {0.15, 0.45}, {0.15, 0.45}}), restart_args, "run");
  EXPECT_EQ(hash_of(log), hash);
  EXPECT_EQ(polydem::restore_world(polydem::read_checkpoint((part / "checkpoint.bin").string()), "part").step_count,
            24000u);
  for (const char* f : {"energy.csv", "contacts.csv"})
    if (fs::exists(dir / "full" / f)) expect_tail_of(slurp(dir / "full" / f), slurp(part / f), f);
  EXPECT_NE(slurp(part / "run.json").find("\"status\": \"completed\""), std::string::npos);
  // No row is lost over several resumes: every row of the uninterrupted energy.csv is in
  // the final file or in one of the files kept from the interrupted runs.
  std::set<std::string> kept;
  for (const auto& e : fs::directory_iterator(part))
    if (e.path().filename().string().rfind("energy.csv", 0) == 0)
      for (const std::string& r : rows(slurp(e.path()))) kept.insert(r);
  std::size_t lost = 0;
  for (const std::string& r : rows(slurp(dir / "full" / "energy.csv"))) lost += kept.count(r) == 0;
  EXPECT_EQ(lost, 0u) << "rows of energy.csv lost over the resumes";

  // A checkpoint after every step: the process spends most of its time writing them, so
  // the kill lands in a write (temporary file, fsync, rename, .prev link) or between the
  // two renames. The files must still load and the resumed result must not change.
  const fs::path busy = dir / "busy";
  for (double d : {0.2 * full + 0.05, 0.05}) {
    const Outcome o = launch(fs::exists(busy / "checkpoint.bin") ? restart_args(cmd(busy, "1"), busy) : cmd(busy, "1"),
                             dir / "busy_kill.log", d);
    const Integrity n = check_integrity(busy);
    std::cout << "[ info ] run (checkpoint every step) kill after " << d << " s: " << (o.killed ? "killed" : "had exited")
              << "; " << n.checkpoints << " checkpoints load, " << n.temporary << " temporary files left\n";
    EXPECT_GE(n.checkpoints, 1);
  }
  // The rest with the usual cadence (the cadence does not enter the state: docs/checkpoint.md).
  ASSERT_EQ(launch(restart_args(cmd(busy, "6000"), busy), dir / "busy_final.log").exit_code, 0)
      << slurp(dir / "busy_final.log");
  EXPECT_EQ(hash_of(dir / "busy_final.log"), hash);
}

TEST(KillResume, PathKilledAtRandomMomentsEqualsUninterrupted) {
  const fs::path dir = temp_dir("path");
  const fs::path exp = dir / "path.toml";
  std::ofstream(exp) << slurp(fs::path(POLYDEM_SOURCE_DIR) / "tests/data/small_biaxial.toml")
                     << "\n[path]\npq_over_p0 = [[1.0, 0.2], [1.2, 0.2], [1.0, 0.0]]\n";
  auto cmd = [&](const fs::path& out) {
    return std::vector<std::string>{"path", exp.string(), "-q", "-o", out.string(), "--checkpoint-every", "2000"};
  };
  const double full = seconds_of(cmd(dir / "full"), dir / "full.log");
  const std::string hash = hash_of(dir / "full.log");
  ASSERT_FALSE(hash.empty()) << slurp(dir / "full.log");
  std::cout << "[ info ] uninterrupted path: " << full << " s\n";
  const fs::path part = dir / "part";
  // The isotropic preparation takes most of the first half of the run and writes no
  // checkpoint: the second kill comes late enough for a fresh start to have written some.
  const fs::path log = kill_and_restart(cmd(part), part, delays(7, full, {{0.0, 0.1}, {0.6, 0.9}, {0.05, 0.2}}), restart_args, "path");
  EXPECT_EQ(hash_of(log), hash);
  EXPECT_EQ(rows(slurp(part / "path.csv")), rows(slurp(dir / "full" / "path.csv")));
  // Restarting a path that had finished (its final checkpoint) changes nothing: this used
  // to crash (an empty result list read at the end of the path).
  const fs::path again = dir / "path_again.log";
  ASSERT_EQ(launch(restart_args(cmd(part), part), again).exit_code, 0) << slurp(again);
  EXPECT_EQ(hash_of(again), hash);
  EXPECT_EQ(rows(slurp(part / "path.csv")), rows(slurp(dir / "full" / "path.csv")));
}

TEST(KillResume, SweepKilledAtRandomMomentsEqualsUninterrupted) {
  const fs::path dir = temp_dir("sweep");
  // The tiny sweep of tests/test_sweep.cpp (6 x 6 grains, 2 states x 2 samples).
  const std::string exp = polydem::test::tiny_sweep_experiment(dir);
  auto cmd = [&](const fs::path& out) {
    return std::vector<std::string>{"sweep", exp, "-q", "--jobs", "2", "-o", out.string()};
  };
  const double full = seconds_of(cmd(dir / "full"), dir / "full.log");
  const fs::path part = dir / "part";
  // The same command every time: an existing sweep directory is resumed. A unit takes a
  // good part of the run and only finished units survive a kill, so the second kill comes
  // late enough for a fresh start to have finished some.
  kill_and_restart(cmd(part), part, delays(99, full, {{0.0, 0.1}, {0.5, 0.8}, {0.2, 0.5}}), nullptr, "sweep");
  // Every file of the uninterrupted sweep, byte for byte (the command line in the CSV
  // headers is the same: the same command).
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir / "full")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), dir / "full");
    ASSERT_TRUE(fs::exists(part / rel)) << rel;
    EXPECT_EQ(slurp(e.path()), slurp(part / rel)) << rel;
    ++files;
  }
  EXPECT_GE(files, 6);
}

TEST(KillResume, BiaxialKilledAtRandomMomentsEqualsUninterrupted) {
  const fs::path dir = temp_dir("biaxial");
  const std::string exp = polydem::test::small_experiment_path();  // 8 x 8 grains
  auto cmd = [&](const fs::path& out) {
    return std::vector<std::string>{"biaxial", exp, "-q", "-o", out.string(), "--checkpoint-every", "3000"};
  };
  const double full = seconds_of(cmd(dir / "full"), dir / "full.log");
  std::cout << "[ info ] uninterrupted biaxial: " << full << " s\n";
  const fs::path part = dir / "part";
  kill_and_restart(cmd(part), part, delays(31, full, {{0.0, 0.1}, {0.4, 0.8}, {0.1, 0.3}}), restart_args, "biaxial");
  EXPECT_EQ(rows(slurp(part / "biaxial.csv")), rows(slurp(dir / "full" / "biaxial.csv")));
}

/// A unit command (probe, reload) on `exp` in `dir`, uninterrupted and killed at random
/// moments (seed) with restarts: the same `tables` (CSV rows) and summary.
static void unit_command_killed_equals_uninterrupted(const std::string& command, const std::string& exp, const fs::path& dir,
                                                     std::uint64_t seed, const std::vector<std::string>& tables) {
  auto cmd = [&](const fs::path& out) {
    return std::vector<std::string>{command, exp, "-q", "-j", "2", "-o", out.string()};
  };
  const double full = seconds_of(cmd(dir / "full"), dir / "full.log");
  std::cout << "[ info ] uninterrupted " << command << ": " << full << " s\n";
  const fs::path part = dir / "part";
  kill_and_restart(cmd(part), part, delays(seed, full, {{0.0, 0.1}, {0.5, 0.9}, {0.2, 0.6}}), restart_units, command);
  for (const std::string& f : tables) EXPECT_EQ(rows(slurp(part / f)), rows(slurp(dir / "full" / f))) << f;
  EXPECT_EQ(results_of(part / "summary.json"), results_of(dir / "full" / "summary.json"));
}

TEST(KillResume, ProbeKilledAtRandomMomentsEqualsUninterrupted) {
  const fs::path dir = temp_dir("probe");
  // 6 x 6 grains, 4 directions; seed 2 (seed 1 at this size finds no equilibrium at q = p/4).
  const std::string exp = polydem::test::edited_copy(polydem::test::tiny_sweep_experiment(dir),
                                                     {{"seed = 1", "seed = 2"}, {"seed = 1", "seed = 2"}}, "",
                                                     dir / "probe.toml");
  unit_command_killed_equals_uninterrupted("probe", exp, dir, 47, {"envelope.csv", "paths.csv"});
}

TEST(KillResume, ReloadKilledAtRandomMomentsEqualsUninterrupted) {
  const fs::path dir = temp_dir("reload");
  const fs::path exp = dir / "reload.toml";
  std::ofstream(exp) << polydem::test::tiny_reload_experiment_text();  // 6 x 6 grains, 4 + 1 reloads
  unit_command_killed_equals_uninterrupted("reload", exp.string(), dir, 53, {"reload.csv", "contours.csv"});
}
