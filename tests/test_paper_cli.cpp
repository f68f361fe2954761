// `polydem paper` (apps/cmd_paper.cpp) end to end on tiny settings (hidden --experiment):
// every step runs and the report is written; a run stopped in the middle of its sweep,
// by SIGTERM sent to the `paper` process alone or by SIGINT sent to its process group (as
// Ctrl-C does), and continued with --resume gives the same results, file for file, as an
// uninterrupted run (docs/paper.md, "Stopping and resuming").
#include <sys/wait.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "file_util.hpp"
#include "process_support.hpp"
#include "polydem/version.hpp"

namespace fs = std::filesystem;
using polydem::test::csv_rows;
using polydem::test::slurp;

namespace {

using polydem::test::sh;  // process_support.hpp

/// paper.toml made tiny: 6 x 6 grains, t0 = 50 t_s, 4 probe directions, a biaxial test
/// in steps of q/p = 0.2, a sweep of 3 states x 2 samples, 2 reload directions.
std::string tiny_paper_experiment(const fs::path& dir) {
  return polydem::test::edited_copy(
      fs::path(POLYDEM_SOURCE_DIR) / "examples" / "experiments" / "paper.toml",
      {{"nx = 20", "nx = 6"},
       {"ny = 20", "ny = 6"},
       {"width = 0.02", "width = 0.006"},
       {"height = 0.02", "height = 0.006"},
       {"t0_over_ts = 1250.0", "t0_over_ts = 50.0"},
       {"dq_over_p = 0.05", "dq_over_p = 0.2"},
       {"directions = 24", "directions = 4"},
       {"seed = 1", "seed = 2"},    // [simulation]
       {"seed = 1", "seed = 2"}},  // [sample]: seed 1 at 6 x 6 finds no isotropic equilibrium
      "\n[sweep]\np_over_p0 = [1.0]\nq_over_p = [0.1, 0.2, 0.3]\nsamples = 2\n\n[reload]\ndirections = 2\nsamples = 20\n",
      dir / "tiny.toml");
}

/// The data each step leaves (CSV rows without the provenance header, which names the
/// command line; the sweep's files, which hold no command line, byte for byte).
void expect_same_results(const fs::path& a, const fs::path& b) {
  for (const char* f : {"central/envelope.csv", "central/paths.csv", "biaxial/biaxial.csv", "reload/contours.csv"}) {
    ASSERT_TRUE(fs::exists(a / f)) << a / f;
    ASSERT_TRUE(fs::exists(b / f)) << b / f;
    EXPECT_EQ(csv_rows(slurp(a / f)), csv_rows(slurp(b / f))) << f;
  }
  for (const char* f : {"sweep/sweep.csv", "sweep/sweep_summary.json"}) EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  for (const char* f : {"central/summary.json", "reload/summary.json"}) {
    nlohmann::json ja = nlohmann::json::parse(slurp(a / f)), jb = nlohmann::json::parse(slurp(b / f));
    for (auto* j : {&ja, &jb})  // what says how and when it was run, not what it found
      for (const char* k : {"wall_seconds", "jobs", "run", "command", "resumed"}) j->erase(k);
    EXPECT_EQ(ja, jb) << f;
  }
}

struct PaperCli : ::testing::Test {
  fs::path dir;
  std::string exp;
  void SetUp() override {
    dir = polydem::test::fresh_dir("test_paper_tmp", ::testing::UnitTest::GetInstance()->current_test_info()->name());
    exp = tiny_paper_experiment(dir);
  }
  std::string paper(const std::string& out) const {
    return std::string(POLYDEM_BINARY_DIR) + "/polydem paper -q -j 2 --experiment " + exp + " -o " + (dir / out).string();
  }
};

// The report's "settings:" line comes from the experiment file the run wrote. The files
// of the committed full and --quick runs (docs/results/paper*/experiments) must read as
// the paper's and the --quick settings. If this fails after a change of the embedded
// paper.toml, those committed results were made with other settings than this build's:
// regenerate them (docs/paper.md) rather than loosen the test.
TEST_F(PaperCli, ReportOnlyNamesTheSettingsOfTheRunsFile) {
  const fs::path results = fs::path(POLYDEM_SOURCE_DIR) / "docs" / "results";
  for (const auto& [run, want] : std::vector<std::pair<std::string, std::string>>{
           {"paper", "- settings: full (the paper's)"}, {"paper-quick", "- settings: **--quick**"}}) {
    const fs::path out = dir / run;
    fs::create_directories(out / "experiments");
    fs::copy_file(results / run / "experiments" / "central.toml", out / "experiments" / "central.toml");
    ASSERT_EQ(sh(std::string(POLYDEM_BINARY_DIR) + "/polydem paper -q --report-only -o " + out.string()), 0);
    EXPECT_NE(slurp(out / "report.md").find(want), std::string::npos) << run;
  }
  // No experiment file: not known, whatever the command line says.
  fs::create_directories(dir / "none");
  ASSERT_EQ(sh(std::string(POLYDEM_BINARY_DIR) + "/polydem paper -q --report-only -o " + (dir / "none").string()), 0);
  EXPECT_NE(slurp(dir / "none" / "report.md").find("- settings: not known"), std::string::npos);
}

TEST_F(PaperCli, EveryStepRunsAndTheReportIsWritten) {
  ASSERT_EQ(sh(paper("a") + " 2>/dev/null"), 0);
  const nlohmann::json steps = nlohmann::json::parse(slurp(dir / "a" / "steps.json"));
  ASSERT_EQ(steps["steps"].size(), 5u);
  for (const auto& s : steps["steps"]) {
    EXPECT_TRUE(s["done"].get<bool>()) << s["name"];
    EXPECT_EQ(s["rc"].get<int>(), 0) << s["name"];
  }
  const std::string report = slurp(dir / "a" / "report.md");
  EXPECT_EQ(report.find("Incomplete"), std::string::npos);
  // The report names the build that made the results (every step's RunInfo "git").
  EXPECT_NE(report.find(std::string("results made by: polydem ") + polydem::kVersion + " (git " + polydem::kGitRevision + ")"),
            std::string::npos)
      << report.substr(0, 600);
  for (const char* f : {"central/summary.json", "biaxial/biaxial.csv", "sweep/sweep_summary.json", "reload/summary.json"})
    EXPECT_TRUE(fs::exists(dir / "a" / f)) << f;
  // A user's experiment file is not reported as the paper's settings, also when the
  // report is rewritten from the directory alone.
  EXPECT_NE(report.find("- settings: **custom**"), std::string::npos) << report.substr(0, 900);
  EXPECT_EQ(report.find("full (the paper's)"), std::string::npos);
  ASSERT_EQ(sh(std::string(POLYDEM_BINARY_DIR) + "/polydem paper -q --report-only -o " + (dir / "a").string()), 0);
  EXPECT_NE(slurp(dir / "a" / "report.md").find("- settings: **custom**"), std::string::npos);
  // A finished run is not run over by mistake: a second run needs --force or --resume.
  EXPECT_EQ(sh(paper("a") + " 2>/dev/null"), 2);
  // --resume of a finished run keeps every step (nothing but the plot runs again).
  ASSERT_EQ(sh(paper("a") + " --resume 2>/dev/null"), 0);
  const nlohmann::json again = nlohmann::json::parse(slurp(dir / "a" / "steps.json"));
  for (std::size_t i = 0; i + 1 < again["steps"].size(); ++i)
    EXPECT_EQ(again["steps"][i]["seconds"], steps["steps"][i]["seconds"]) << again["steps"][i]["name"];
  // --resume and --force contradict each other.
  EXPECT_EQ(sh(paper("a") + " --resume --force 2>/dev/null"), 2);
}

int count_finished_units(const fs::path& sweep) {
  int n = 0;
  if (fs::exists(sweep / "units"))
    for (const auto& e : fs::directory_iterator(sweep / "units")) n += fs::exists(e.path() / "summary.json");
  return n;
}

/// SIGKILLs a child still running when a test returns early (a failed ASSERT).
struct Reap {
  pid_t pid;
  ~Reap() {
    if (pid > 0 && waitpid(pid, nullptr, WNOHANG) == 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  }
};

/// Starts paper on `out`, waits until its sweep has finished a unit, sends `sig` to the
/// paper process alone or (`group`) to its process group, as Ctrl-C does, and checks that
/// the sweep stopped cleanly and the paper run with it.
void stop_during_sweep(const PaperCli& t, const fs::path& out, int sig, bool group) {
  const std::string log = out.string() + ".log";
  Reap child{polydem::test::spawn_polydem({"paper", "-j", "1", "--experiment", t.exp, "-o", out.string()}, log, group)};
  ASSERT_GT(child.pid, 0);
  for (int i = 0; i < 6000 && count_finished_units(out / "sweep") == 0; ++i) {  // at most 10 minutes
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    int st = 0;
    if (waitpid(child.pid, &st, WNOHANG) == child.pid) {
      child.pid = -1;
      FAIL() << "paper ended before its sweep had a unit: " << slurp(log);
    }
  }
  ASSERT_GT(count_finished_units(out / "sweep"), 0);
  kill(group ? -child.pid : child.pid, sig);
  int st = 0;
  ASSERT_EQ(waitpid(child.pid, &st, 0), child.pid);
  child.pid = -1;
  ASSERT_TRUE(WIFEXITED(st)) << slurp(log);
  EXPECT_EQ(WEXITSTATUS(st), 128 + sig) << slurp(log);
  // The sweep got exactly one copy of the signal and stopped cleanly: its own message and
  // exit code (a second copy would have killed it before its handler's message).
  EXPECT_NE(slurp(log).find("polydem: interrupted by signal " + std::to_string(sig)), std::string::npos) << slurp(log);
  const nlohmann::json steps = nlohmann::json::parse(slurp(out / "steps.json"));
  EXPECT_TRUE(steps["steps"][0]["done"].get<bool>());  // central
  EXPECT_TRUE(steps["steps"][1]["done"].get<bool>());  // biaxial
  EXPECT_EQ(steps["steps"][2]["rc"].get<int>(), 128 + sig) << slurp(log);
  EXPECT_FALSE(steps["steps"][2]["done"].get<bool>());
  EXPECT_FALSE(steps["steps"][3]["done"].get<bool>());  // reload
  EXPECT_NE(slurp(out / "report.md").find("Incomplete"), std::string::npos);
  EXPECT_LT(count_finished_units(out / "sweep"), 6);
}

TEST_F(PaperCli, SigtermDuringTheSweepThenResumeEqualsUninterrupted) {
  ASSERT_EQ(sh(paper("a") + " 2>/dev/null"), 0);
  ASSERT_NO_FATAL_FAILURE(stop_during_sweep(*this, dir / "b", SIGTERM, false));  // kill PID: paper alone
  ASSERT_NO_FATAL_FAILURE(stop_during_sweep(*this, dir / "c", SIGINT, true));    // Ctrl-C: the process group
  for (const char* out : {"b", "c"}) {
    ASSERT_EQ(sh(paper(out) + " --resume 2>/dev/null"), 0) << out;
    expect_same_results(dir / "a", dir / out);
    const nlohmann::json done = nlohmann::json::parse(slurp(dir / out / "steps.json"));
    for (const auto& s : done["steps"]) EXPECT_TRUE(s["done"].get<bool>()) << out << " " << s["name"];
    EXPECT_EQ(slurp(dir / out / "report.md").find("Incomplete"), std::string::npos) << out;
  }
}

}  // namespace
