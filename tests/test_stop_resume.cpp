// Stop and resume of the long experiment commands (issue 6, docs/checkpoint.md "Which
// commands checkpoint how"): `biaxial` (checkpoints like `path`), `probe` and `reload`
// (resumable at unit granularity: base state + one file per finished unit) and `sweep`
// (stop handlers). For each: a deterministic simulated kill (--stop-after-steps /
// --stop-after-units, exit 137) and a real SIGTERM once the process is running (after its
// run.json / first unit exists: the handlers are installed by then), which must end with
// exit 128 + 15, status "interrupted" and the state on disk; the resumed run's results
// (CSV bodies, summary / run.json minus wall time and command line) equal an
// uninterrupted run's.
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "experiment_support.hpp"
#include "polydem/probe.hpp"
#include "polydem/reload.hpp"
#include "polydem/run_control.hpp"
#include "file_util.hpp"
#include "process_support.hpp"

namespace {

namespace fs = std::filesystem;
using polydem::test::slurp;
using Clock = std::chrono::steady_clock;

fs::path temp_dir(const std::string& name) { return polydem::test::fresh_dir("test_stop_resume_tmp", name); }

struct Ended {
  int exit_code = -1;       ///< -1 when ended by a signal
  bool signalled = false;   ///< we sent the signal while it was running
};

/// Runs `polydem ARGS...` (stdout+stderr to `log`). With `sig`, sends it as soon as
/// `ready()` holds (polled), unless the process ended before.
Ended launch(const std::vector<std::string>& args, const fs::path& log, int sig = 0,
             const std::function<bool()>& ready = {}) {
  const pid_t pid = polydem::test::spawn_polydem(args, log);
  Ended e;
  if (pid < 0) return e;
  int status = 0;
  bool waited = false;
  if (sig) {
    const auto until = Clock::now() + std::chrono::seconds(120);
    while (Clock::now() < until) {
      if (waitpid(pid, &status, WNOHANG) == pid) {
        waited = true;
        break;
      }
      if (ready()) {
        kill(pid, sig);
        e.signalled = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  if (!waited) waitpid(pid, &status, 0);
  e.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return e;
}

std::vector<std::string> rows(const fs::path& csv) { return polydem::test::csv_rows(slurp(csv)); }

/// A summary / run.json without what differs between any two runs (wall time, command line).
nlohmann::json results_of(const fs::path& json) {
  nlohmann::json j = nlohmann::json::parse(slurp(json));
  for (const char* k : {"wall_seconds", "command"}) j.erase(k);
  return j;
}

void expect_same(const fs::path& a, const fs::path& b, const std::vector<std::string>& csvs, const char* json) {
  for (const std::string& f : csvs) {
    ASSERT_TRUE(fs::exists(b / f)) << b / f;
    EXPECT_FALSE(rows(a / f).empty()) << a / f;
    EXPECT_EQ(rows(a / f), rows(b / f)) << f;
  }
  EXPECT_EQ(results_of(a / json), results_of(b / json)) << json;
}

std::string status_of(const fs::path& dir) {
  return nlohmann::json::parse(slurp(dir / "run.json")).value("status", std::string());
}

int unit_files(const fs::path& dir) {
  int n = 0;
  if (fs::exists(dir / "units"))
    for (const auto& e : fs::directory_iterator(dir / "units")) n += e.path().extension() == ".ckpt";
  return n;
}

// --- library: unit encodings, Interrupted ----------------------------------------------

TEST(StopResume, UnitResultsRoundTripBitExactly) {
  polydem::ProbeOutcome o;
  o.result.theta = 0.1;
  o.result.dsigma = 1.0 / 3.0;
  o.result.deps = {1e-300, -4.9e-324};
  o.result.deps_p = {-0.0, 2.5e-7};
  o.raw_deps = {1.0 / 7.0, 3e-9};
  o.raw_deps_p = {-1e-12, 6.02e23};
  o.unbalanced = 1e-4;
  o.ok = true;
  o.reason = "why";
  o.steps = 123456789;
  o.path = {{0, 1e-5, 1.5, -2.5, 1e-8, 2e-8}, {1, 2e-5, -0.0, 3.0, 4e-9, -5e-9}};
  const std::string b = polydem::encode_probe_outcome(o);
  EXPECT_EQ(polydem::encode_probe_outcome(polydem::decode_probe_outcome(b, "mem")), b);
  EXPECT_THROW(polydem::decode_probe_outcome(b.substr(0, b.size() - 1), "mem"), polydem::InputError);

  polydem::ReloadCurve c;
  c.theta = 0.785;
  c.ok = true;
  c.steps = 42;
  c.samples = {{}, {1, 1e-6, 0.5, 0.25, -0.125, 1e-9, -2e-9, 3e-9, -4e-9, 1e-3}};
  const std::string r = polydem::encode_reload_curve(c);
  EXPECT_EQ(polydem::encode_reload_curve(polydem::decode_reload_curve(r, "mem")), r);
  EXPECT_THROW(polydem::decode_reload_curve(r + "x", "mem"), polydem::InputError);
}

TEST(StopResume, StopRequestAbandonsProbesAndReloadsAtTheirNextStep) {
  const polydem::ExperimentConfig cfg = polydem::test::small_experiment();
  const auto s = polydem::make_specimen(cfg);
  polydem::request_stop(SIGTERM);
  int saved = 0;
  polydem::UnitStore<polydem::ProbeOutcome> store;
  store.save = [&](std::size_t, const polydem::ProbeOutcome&) { ++saved; };
  EXPECT_THROW(polydem::run_probes(*s, cfg, polydem::probe_directions(4), 1.0, 2, nullptr, {}, &store),
               polydem::Interrupted);
  EXPECT_THROW(polydem::run_reloads(*s, cfg, {0.0, 1.0}, 1.0, 1), polydem::Interrupted);
  polydem::request_stop(0);
  EXPECT_EQ(saved, 0);  // nothing half-done is recorded
}

// --- biaxial -----------------------------------------------------------------------------

TEST(StopResume, BiaxialStoppedOrTerminatedAndResumedEqualsUninterrupted) {
  const fs::path dir = temp_dir("biaxial");
  const std::string exp = polydem::test::edited_copy(polydem::test::small_experiment_path(),
                                                     {{"max_q_over_p = 0.95", "max_q_over_p = 0.3"}}, "",
                                                     dir / "biaxial.toml");
  auto cmd = [&](const fs::path& out, std::vector<std::string> extra) {
    std::vector<std::string> a = {"biaxial", exp, "-q", "-o", out.string()};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  ASSERT_EQ(launch(cmd(dir / "full", {}), dir / "full.log").exit_code, 0) << slurp(dir / "full.log");
  const auto steps = nlohmann::json::parse(slurp(dir / "full" / "run.json"))["steps"].get<std::uint64_t>();
  ASSERT_GT(steps, 100u);
  const std::string every = std::to_string(steps / 8);

  // Simulated kill (exit 137) in the second half, then --resume.
  const fs::path part = dir / "part";
  ASSERT_EQ(launch(cmd(part, {"--checkpoint-every", every, "--stop-after-steps", std::to_string(steps * 2 / 3)}),
                   dir / "part.log")
                .exit_code,
            137)
      << slurp(dir / "part.log");
  ASSERT_TRUE(fs::exists(part / "checkpoint.bin"));
  ASSERT_EQ(launch(cmd(part, {"--checkpoint-every", every, "--resume"}), dir / "part_resume.log").exit_code, 0)
      << slurp(dir / "part_resume.log");
  expect_same(dir / "full", part, {"biaxial.csv"}, "run.json");

  // SIGTERM once the first periodic checkpoint exists: final checkpoint, "interrupted", 143.
  const fs::path term = dir / "term";
  const Ended e = launch(cmd(term, {"--checkpoint-every", every}), dir / "term.log", SIGTERM,
                         [&] { return fs::exists(term / "checkpoint.bin"); });
  ASSERT_TRUE(e.signalled) << slurp(dir / "term.log");
  ASSERT_EQ(e.exit_code, 128 + SIGTERM) << slurp(dir / "term.log");
  EXPECT_EQ(status_of(term), "interrupted");
  EXPECT_FALSE(fs::exists(term / "biaxial.csv"));
  ASSERT_EQ(launch(cmd(term, {"--checkpoint-every", every, "--resume"}), dir / "term_resume.log").exit_code, 0)
      << slurp(dir / "term_resume.log");
  expect_same(dir / "full", term, {"biaxial.csv"}, "run.json");
}

// --- probe and reload ----------------------------------------------------------------------

/// Uninterrupted vs stopped after 2 units (exit 137) + --resume vs SIGTERM after the first
/// unit (exit 143) + --resume, for `probe` or `reload` on one thread.
void units_stop_resume(const std::string& command, const std::string& exp, const fs::path& dir,
                       const std::vector<std::string>& csvs, int units) {
  auto cmd = [&](const fs::path& out, std::vector<std::string> extra) {
    std::vector<std::string> a = {command, exp, "-q", "-j", "1", "-o", out.string()};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  ASSERT_EQ(launch(cmd(dir / "full", {}), dir / "full.log").exit_code, 0) << slurp(dir / "full.log");
  EXPECT_EQ(unit_files(dir / "full"), units);

  const fs::path part = dir / "part";
  ASSERT_EQ(launch(cmd(part, {"--stop-after-units", "2"}), dir / "part.log").exit_code, 137) << slurp(dir / "part.log");
  EXPECT_EQ(unit_files(part), 2);
  EXPECT_TRUE(fs::exists(part / "state.ckpt"));
  // Without --resume an existing directory is refused (as for run and path).
  EXPECT_EQ(launch(cmd(part, {}), dir / "part_refused.log").exit_code, 2) << slurp(dir / "part_refused.log");
  ASSERT_EQ(launch(cmd(part, {"--resume"}), dir / "part_resume.log").exit_code, 0) << slurp(dir / "part_resume.log");
  expect_same(dir / "full", part, csvs, "summary.json");

  const fs::path term = dir / "term";
  const Ended e = launch(cmd(term, {}), dir / "term.log", SIGTERM, [&] { return unit_files(term) >= 1; });
  ASSERT_TRUE(e.signalled) << slurp(dir / "term.log");
  ASSERT_EQ(e.exit_code, 128 + SIGTERM) << slurp(dir / "term.log");
  EXPECT_EQ(status_of(term), "interrupted");
  EXPECT_TRUE(fs::exists(term / "state.ckpt"));
  EXPECT_GE(unit_files(term), 1);
  EXPECT_LT(unit_files(term), units);
  EXPECT_FALSE(fs::exists(term / "summary.json"));
  ASSERT_EQ(launch(cmd(term, {"--resume"}), dir / "term_resume.log").exit_code, 0) << slurp(dir / "term_resume.log");
  expect_same(dir / "full", term, csvs, "summary.json");
  // Resuming a finished run only reloads its units: the same results again.
  ASSERT_EQ(launch(cmd(term, {"--resume"}), dir / "term_again.log").exit_code, 0) << slurp(dir / "term_again.log");
  expect_same(dir / "full", term, csvs, "summary.json");
}

TEST(StopResume, ProbeStoppedOrTerminatedAndResumedEqualsUninterrupted) {
  const fs::path dir = temp_dir("probe");
  // tests/data/small_biaxial.toml: 4 probes + the null probe (drift correction).
  units_stop_resume("probe", polydem::test::small_experiment_path(), dir, {"envelope.csv", "paths.csv"}, 5);
}

TEST(StopResume, ReloadStoppedOrTerminatedAndResumedEqualsUninterrupted) {
  const fs::path dir = temp_dir("reload");
  // 4 directions + 45 degrees + the null reload.
  const fs::path exp = dir / "reload.toml";
  std::ofstream(exp) << polydem::test::tiny_reload_experiment_text();
  units_stop_resume("reload", exp.string(), dir, {"reload.csv", "contours.csv"}, 6);
}

// --- sweep -------------------------------------------------------------------------------

TEST(StopResume, SweepTerminatedThenRerunEqualsUninterrupted) {
  const fs::path dir = temp_dir("sweep");
  const std::string exp = polydem::test::tiny_sweep_experiment(dir);
  auto cmd = [&](const fs::path& out) {
    return std::vector<std::string>{"sweep", exp, "-q", "--jobs", "1", "-o", out.string()};
  };
  ASSERT_EQ(launch(cmd(dir / "full"), dir / "full.log").exit_code, 0) << slurp(dir / "full.log");
  const fs::path term = dir / "term";
  auto finished = [&] {
    int n = 0;
    if (fs::exists(term / "units"))
      for (const auto& e : fs::directory_iterator(term / "units")) n += fs::exists(e.path() / "summary.json");
    return n;
  };
  const Ended e = launch(cmd(term), dir / "term.log", SIGTERM, [&] { return finished() >= 1; });
  ASSERT_TRUE(e.signalled) << slurp(dir / "term.log");
  ASSERT_EQ(e.exit_code, 128 + SIGTERM) << slurp(dir / "term.log");
  EXPECT_NE(slurp(dir / "term.log").find("rerun the same command"), std::string::npos) << slurp(dir / "term.log");
  EXPECT_GE(finished(), 1);
  EXPECT_LT(finished(), 4);
  EXPECT_FALSE(fs::exists(term / "sweep.csv"));
  ASSERT_EQ(launch(cmd(term), dir / "term_rerun.log").exit_code, 0) << slurp(dir / "term_rerun.log");
  for (const char* f : {"sweep.csv", "sweep_summary.json"}) EXPECT_EQ(slurp(dir / "full" / f), slurp(term / f)) << f;
}

}  // namespace
