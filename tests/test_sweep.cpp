// Stress-space sweep (sweep.hpp, apps/cmd_sweep.cpp): [sweep] parsing, merge statistics,
// and the CLI: --jobs 1 == --jobs 2, stop + resume == uninterrupted, task split + merge
// == serial (byte-identical outputs).
#include "file_util.hpp"
#include "process_support.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "experiment_support.hpp"
#include "polydem/experiment.hpp"
#include "polydem/input_error.hpp"
#include "polydem/sweep.hpp"

namespace fs = std::filesystem;
using namespace polydem;

namespace {

fs::path temp_dir(const std::string& name) { return polydem::test::fresh_dir("test_sweep_tmp", name); }

using polydem::test::slurp;  // file_util.hpp

using polydem::test::sh;  // process_support.hpp

std::string exe() { return std::string(POLYDEM_BINARY_DIR) + "/polydem sweep "; }

// Every file the sweep's result consists of, compared byte for byte.
void expect_same_results(const fs::path& a, const fs::path& b) {
  for (const char* f : {"sweep.csv", "sweep_summary.json"}) {
    ASSERT_TRUE(fs::exists(a / f)) << a / f;
    ASSERT_TRUE(fs::exists(b / f)) << b / f;
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  }
  int n = 0;
  for (const auto& e : fs::directory_iterator(a / "units")) {
    for (const char* f : {"summary.json", "envelope.csv"}) {
      const fs::path pa = e.path() / f, pb = b / "units" / e.path().filename() / f;
      if (!fs::exists(pa) && std::string(f) == "envelope.csv") continue;  // failed state: no probes
      ASSERT_TRUE(fs::exists(pb)) << pb;
      EXPECT_EQ(slurp(pa), slurp(pb)) << pa;
    }
    ++n;
  }
  EXPECT_EQ(n, 4);
}

struct SweepCli : ::testing::Test {
  fs::path dir;
  std::string exp;
  void SetUp() override {
    dir = temp_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    exp = polydem::test::tiny_sweep_experiment(dir);
  }
  std::string out(const std::string& n) const { return (dir / n).string(); }
};

}  // namespace

TEST(SweepConfig, DefaultsAndTable) {
  const std::string base = slurp(fs::path(POLYDEM_SOURCE_DIR) / "examples" / "experiments" / "paper.toml");
  const ExperimentConfig d = load_experiment_from_string(base, "paper.toml");
  EXPECT_EQ(d.sweep.samples, 5);
  EXPECT_EQ(d.sweep.q_over_p.size(), 7u);
  EXPECT_EQ(d.sweep.p_over_p0, std::vector<double>{1.0});
  const ExperimentConfig c = load_experiment_from_string(
      base + "\n[sweep]\np_over_p0 = [0.5, 1]\nq_over_p = [0.0, 0.25]\nsamples = 3\ndirections = 8\n", "x.toml");
  EXPECT_EQ(c.sweep.p_over_p0, (std::vector<double>{0.5, 1.0}));
  EXPECT_EQ(c.sweep.q_over_p, (std::vector<double>{0.0, 0.25}));
  EXPECT_EQ(c.sweep.samples, 3);
  EXPECT_EQ(c.sweep.directions, 8);
  const auto units = sweep_units(c);
  ASSERT_EQ(units.size(), 12u);
  EXPECT_EQ(units[5].name, "1_0.5_0.25");
  EXPECT_EQ(sample_config(c, 2).scene.sample.generator.seed, c.scene.sample.generator.seed + 2);
  EXPECT_EQ(sample_config(c, 1).probes.directions, 8);
}

TEST(SweepConfig, Errors) {
  const std::string base = slurp(fs::path(POLYDEM_SOURCE_DIR) / "examples" / "experiments" / "paper.toml");
  auto err = [&](const std::string& table) -> std::string {
    try {
      load_experiment_from_string(base + "\n[sweep]\n" + table + "\n", "x.toml");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(err("q_over_p = [0.2, 0.1]").find("sweep.q_over_p"), std::string::npos);
  EXPECT_NE(err("q_over_p = [0.2, 0.1]").find("strictly increasing"), std::string::npos);
  EXPECT_NE(err("q_over_p = [1.0]").find("sweep.q_over_p"), std::string::npos);
  EXPECT_NE(err("q_over_p = 0.3").find("expected an array"), std::string::npos);
  EXPECT_NE(err("p_over_p0 = [0.0]").find("sweep.p_over_p0"), std::string::npos);
  EXPECT_NE(err("samples = 0").find("sweep.samples"), std::string::npos);
  EXPECT_NE(err("directions = 2").find("sweep.directions"), std::string::npos);
  EXPECT_NE(err("bogus = 1").find("unknown key"), std::string::npos);
}

TEST(ExperimentConfig, RampOfMoreThan1e12StepsIsRefused) {
  // Fuzzing finding: with dt_factor = 5e-162 the default record_every (t0 / dt / 50)
  // overflowed the double -> uint64 conversion (undefined behaviour).
  const std::string text = "[simulation]\ndt_factor = 5e-162\n[sample]\nnx = 4\n";
  try {
    (void)load_experiment_from_string(text, "x.toml");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "simulation.dt_factor") << e.what();
    EXPECT_EQ(e.line(), 2) << e.what();
    EXPECT_NE(std::string(e.what()).find("more than 1e12 time steps"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW((void)load_experiment_from_string("[simulation]\ndt_factor = 0.03\n[sample]\nnx = 4\n", "x.toml"));
}

TEST(SweepMerge, Statistics) {
  const MeanErr m = mean_err({1.0, 2.0, 3.0});
  EXPECT_DOUBLE_EQ(m.mean, 2.0);
  EXPECT_DOUBLE_EQ(m.sd, 1.0);
  EXPECT_NEAR(m.se, 1.0 / std::sqrt(3.0), 1e-15);
  const MeanErr c = circular_mean_err_deg({350.0, 10.0});
  EXPECT_NEAR(c.mean < 180 ? c.mean : c.mean - 360.0, 0.0, 1e-9);
  EXPECT_NEAR(c.sd, std::sqrt(200.0), 1e-9);
  EXPECT_NEAR(linear_root({0.1, 0.2, 0.3}, {3.0, 2.0, 1.0}), 0.4, 1e-12);
  EXPECT_TRUE(std::isnan(linear_root({0.1, 0.2}, {1.0, 2.0})));
  EXPECT_TRUE(std::isnan(linear_root({0.1}, {1.0})));
}

TEST_F(SweepCli, JobsOneAndTwoAreIdentical) {
  ASSERT_EQ(sh(exe() + exp + " -q --jobs 1 -o " + out("a")), 0);
  ASSERT_EQ(sh(exe() + exp + " -q --jobs 2 -o " + out("b")), 0);
  expect_same_results(out("a"), out("b"));
  // A finished sweep run again does nothing and changes nothing.
  const std::string before = slurp(out("a") + "/units/0_1_0.1/summary.json");
  ASSERT_EQ(sh(exe() + exp + " -q -o " + out("a")), 0);
  EXPECT_EQ(slurp(out("a") + "/units/0_1_0.1/summary.json"), before);
  // Rows: one per unit.
  const std::string csv = slurp(out("a") + "/sweep.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  // Figures (python/polydem_plot.py, plot_sweep), when matplotlib is there.
  if (sh("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") != 0) GTEST_SKIP() << "no matplotlib";
  ASSERT_EQ(sh("/usr/bin/python3 " + std::string(POLYDEM_SOURCE_DIR) + "/python/polydem_plot.py " + out("a") +
               " > /dev/null"),
            0);
  EXPECT_TRUE(fs::exists(out("a") + "/fig3_stress_space.png"));
  EXPECT_TRUE(fs::exists(out("a") + "/fig3_directions.png"));
}

TEST_F(SweepCli, StoppedAndResumedEqualsUninterrupted) {
  ASSERT_EQ(sh(exe() + exp + " -q --jobs 2 -o " + out("a")), 0);
  EXPECT_EQ(sh(exe() + exp + " -q --jobs 1 --stop-after-units 3 -o " + out("b")), 137);
  EXPECT_FALSE(fs::exists(out("b") + "/sweep.csv"));
  ASSERT_EQ(sh(exe() + exp + " -q --jobs 2 -o " + out("b")), 0);
  expect_same_results(out("a"), out("b"));
}

// Refused options and environments write nothing: the output directory is not made.
TEST_F(SweepCli, RefusedTaskOrMergeMakesNoDirectory) {
  EXPECT_EQ(sh(exe() + exp + " -q --task-index 5 --task-count 2 -o " + out("t") + " 2>/dev/null"), 2);
  EXPECT_EQ(sh("SLURM_ARRAY_TASK_ID=7 SLURM_ARRAY_TASK_COUNT=2 " + exe() + exp + " -q -o " + out("s") + " 2>/dev/null"),
            2);
  EXPECT_EQ(sh(exe() + exp + " -q --merge -o " + out("m") + " 2>/dev/null"), 2);  // nothing to merge
  for (const char* d : {"t", "s", "m"}) EXPECT_FALSE(fs::exists(out(d))) << out(d);
}

TEST_F(SweepCli, TaskSplitThenMergeEqualsSerial) {
  ASSERT_EQ(sh(exe() + exp + " -q --jobs 2 -o " + out("a")), 0);
  ASSERT_EQ(sh(exe() + exp + " -q --task-index 0 --task-count 2 -o " + out("b")), 0);
  EXPECT_FALSE(fs::exists(out("b") + "/sweep.csv"));
  EXPECT_EQ(sh(exe() + exp + " -q --merge -o " + out("b") + " 2>/dev/null"), 2);  // incomplete
  ASSERT_EQ(sh("SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=2 " + exe() + exp + " -q -o " + out("b")), 0);
  fs::remove(out("b") + "/sweep.csv");
  ASSERT_EQ(sh(exe() + exp + " -q --merge -o " + out("b")), 0);
  expect_same_results(out("a"), out("b"));
}
