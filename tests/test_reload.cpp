// Load-unload-reload test (docs/experiments.md, "Load-unload-reload"): the contour
// interpolation, the [reload] table, and `polydem reload` end to end on a tiny sample.
#include "experiment_support.hpp"
#include "file_util.hpp"
#include "process_support.hpp"
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polydem/experiment.hpp"
#include "polydem/input_error.hpp"
#include "polydem/reload.hpp"
#include "polydem/specimen_checkpoint.hpp"
#include "polydem/sweep.hpp"

namespace fs = std::filesystem;
using namespace polydem;

namespace {

const std::string kTiny = polydem::test::tiny_reload_experiment_text();

// One directory per test process: ctest -j runs the tests that share the cached runs
// below (e.g. "jobs2") in separate processes at the same time.
fs::path root() { return fs::path(POLYDEM_BINARY_DIR) / "test_reload_tmp" / std::to_string(::getpid()); }

using polydem::test::slurp;  // file_util.hpp

/// The CSV without its '#' provenance header (which holds the command line).
std::string body(const fs::path& p) {
  std::istringstream in(slurp(p));
  std::string out, line;
  while (std::getline(in, line))
    if (!line.starts_with("#")) out += line + "\n";
  return out;
}

fs::path experiment() {
  const fs::path f = root() / "tiny.toml";
  static bool written = false;
  if (!written) {
    fs::create_directories(root());
    std::ofstream(f) << kTiny;
    written = true;
  }
  return f;
}

/// Runs `polydem reload` once per process and directory (fresh output each time).
fs::path run_reload_cli(const std::string& name, int jobs, const std::string& extra = "") {
  static std::set<std::string> done;
  const fs::path d = root() / name;
  if (done.count(name)) return d;
  fs::remove_all(d);
  const std::string cmd = std::string(POLYDEM_BINARY_DIR) + "/polydem reload " + experiment().string() + " -q -o " +
                          d.string() + " --jobs " + std::to_string(jobs) + " " + extra + " >" +
                          (root() / (name + ".log")).string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << cmd << "\n" << slurp(root() / (name + ".log"));
  done.insert(name);
  return d;
}

}  // namespace

TEST(ReloadContours, InterpolationMatchesClosedForm) {
  // Synthetic curve: eps_v = 2 s (linear: exact), eps_gamma = s^2 sampled at s_k = 0.1 k:
  // linear interpolation between s_i and s_i+1 gives s_i^2 + (s_i + s_i+1)(s - s_i).
  std::vector<double> s, ev, eg;
  for (int k = 0; k <= 10; ++k) {
    s.push_back(0.1 * k);
    ev.push_back(0.2 * k);
    eg.push_back(0.01 * k * k);
  }
  for (double level : {0.0, 0.05, 0.1, 0.37, 0.5, 0.99, 1.0}) {
    const auto e = strain_at_level(s, ev, eg, level);
    ASSERT_TRUE(e.has_value()) << level;
    const int i = std::min(9, static_cast<int>(std::floor(level / 0.1 + 1e-12)));
    const double si = 0.1 * i, sj = 0.1 * (i + 1);
    EXPECT_NEAR(e->x, 2.0 * level, 1e-12) << level;
    EXPECT_NEAR(e->y, si * si + (si + sj) * (level - si), 1e-12) << level;
    EXPECT_NEAR(e->y, level * level, 0.0025 + 1e-12) << level;  // within (ds)^2 / 4 of s^2
  }
  EXPECT_FALSE(strain_at_level(s, ev, eg, -0.01).has_value());
  EXPECT_FALSE(strain_at_level(s, ev, eg, 1.01).has_value());
}

TEST(ReloadDirections, FortyFiveInsertedOnce) {
  const auto t4 = reload_directions(4);
  ASSERT_EQ(t4.size(), 5u);
  EXPECT_DOUBLE_EQ(t4[1], std::numbers::pi / 4);
  const auto t8 = reload_directions(8);
  EXPECT_EQ(t8.size(), 8u);  // 45 degrees already present
  const auto t12 = reload_directions(12);
  EXPECT_EQ(t12.size(), 13u);
  for (std::size_t k = 1; k < t12.size(); ++k) EXPECT_LT(t12[k - 1], t12[k]);
}

TEST(ReloadConfig, ParsesAndValidates) {
  const std::string base = std::string(kTiny);
  const ExperimentConfig c = load_experiment_from_string(base, "tiny.toml");
  EXPECT_EQ(c.reload.directions, 4);
  EXPECT_EQ(c.reload.samples, 40);
  EXPECT_DOUBLE_EQ(c.reload.q_over_p, 0.3);
  EXPECT_DOUBLE_EQ(c.reload.unload_over_p, 0.05);
  EXPECT_DOUBLE_EQ(c.reload.amplitude_over_p, 0.15);
  EXPECT_DOUBLE_EQ(c.reload.ramp_over_t0, 4.0);
  auto bad = [&](const std::string& extra) {
    std::string t = base;
    t.replace(t.find("directions = 4"), 14, extra);
    EXPECT_THROW(load_experiment_from_string(t, "bad.toml"), InputError) << extra;
  };
  bad("directions = 0");
  bad("unload_over_p = 0.4");
  bad("amplitude_over_p = -1");
  bad("ramp_over_t0 = 0");
  bad("typo = 1");
  // Step counts stay inside 64 bits (a huge ramp made llround overflow): at most 1000 ramps.
  bad("ramp_over_t0 = 2000");
  EXPECT_NO_THROW(load_experiment_from_string(base + "\n[probes]\nrelax_over_t0 = 1000\n", "ok.toml"));
  try {
    load_experiment_from_string(base + "\n[probes]\nrelax_over_t0 = 2000\n", "bad.toml");
    ADD_FAILURE() << "relax_over_t0 = 2000 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("relax_over_t0"), std::string::npos) << e.what();
  }
}

TEST(ReloadCli, EndToEndWritesFilesAndPassesOldYieldPoint) {
  // Its own directory: ctest runs ResultsIndependentOfJobs in another process at the same
  // time, and a shared directory would be removed under the other's feet.
  const fs::path d = run_reload_cli("end_to_end", 2);
  for (const char* f : {"reload.csv", "contours.csv", "summary.json", "state.ckpt"})
    EXPECT_TRUE(fs::exists(d / f)) << f;
  const nlohmann::json j = nlohmann::json::parse(slurp(d / "summary.json"));
  ASSERT_EQ(j["directions"].size(), 5u);
  const double old_yield = j["old_yield_point"]["dsigma_abs_along_45"].get<double>();
  EXPECT_NEAR(old_yield, std::sqrt(2.0) * 0.05 * j["p0"].get<double>(), 1e-9 * old_yield);
  bool found45 = false;
  for (const auto& dir : j["directions"]) {
    EXPECT_TRUE(dir["ok"].get<bool>()) << dir.dump();
    EXPECT_TRUE(dir.contains("sharp"));
    EXPECT_TRUE(dir.contains("ratio")) << dir.dump();
    if (std::abs(dir["theta_deg"].get<double>() - 45.0) < 1e-9) {
      found45 = true;
      EXPECT_TRUE(dir["passes_old_yield"].get<bool>());
      EXPECT_GT(dir["max_dsigma_abs"].get<double>(), old_yield);
    }
  }
  EXPECT_TRUE(found45);
  // The 45-degree curve in reload.csv: its stress levels pass the old yield point and the
  // recorded applied (dp, dq) lie on the 45-degree line.
  std::istringstream in(body(d / "reload.csv"));
  std::string line;
  std::getline(in, line);
  EXPECT_TRUE(line.starts_with("theta_deg,step,dsigma_abs,dp,dq,deps_v,deps_gamma")) << line;
  double max45 = 0.0;
  int rows45 = 0;
  while (std::getline(in, line)) {
    double th, step, s, dp, dq;
    char c;
    std::istringstream ls(line);
    ls >> th >> c >> step >> c >> s >> c >> dp >> c >> dq;
    if (std::abs(th - 45.0) > 1e-9) continue;
    ++rows45;
    max45 = std::max(max45, s);
    EXPECT_NEAR(dp, dq, 1e-6 * std::max(1.0, s));
  }
  EXPECT_EQ(rows45, 41);
  EXPECT_GT(max45, old_yield);
  // Contours: every level has a point for every direction.
  const std::string con = body(d / "contours.csv");
  EXPECT_EQ(std::count(con.begin(), con.end(), '\n'), 1 + 5 * static_cast<long>(j["contour_levels"].size()));
}

TEST(ReloadCli, ResultsIndependentOfJobs) {
  const fs::path a = run_reload_cli("jobs2", 2);
  ASSERT_TRUE(fs::exists(a / "state.ckpt"));
  // The whole command, preparation included, once more on one thread.
  const fs::path b = run_reload_cli("jobs1", 1);
  EXPECT_EQ(body(a / "reload.csv"), body(b / "reload.csv"));
  EXPECT_EQ(body(a / "contours.csv"), body(b / "contours.csv"));
  const nlohmann::json ja = nlohmann::json::parse(slurp(a / "summary.json"));
  const nlohmann::json jb = nlohmann::json::parse(slurp(b / "summary.json"));
  EXPECT_EQ(ja["directions"], jb["directions"]);
  EXPECT_EQ(ja["state_hash"], jb["state_hash"]);
  // Restarting from the saved reload state gives the same reloads again.
  const fs::path c = run_reload_cli("from", 2, "--from " + (a / "state.ckpt").string());
  EXPECT_EQ(body(a / "reload.csv"), body(c / "reload.csv"));
}

namespace {
using polydem::test::file_tree;
using polydem::test::spit;

int polydem_rc(const std::string& args, const fs::path& log) {
  return polydem::test::sh(std::string(POLYDEM_BINARY_DIR) + "/polydem " + args + " >" + log.string() + " 2>&1");
}
}  // namespace

// A bad --from (damaged, or made by another experiment) is refused before DIR is touched:
// `--force` into a finished run's directory once deleted its units and rewrote its
// run.json before the checkpoint was read; and a state made with another k_n ran with
// it while the outputs reported the experiment's.
TEST(ReloadCli, BadFromIsRefusedBeforeTheOutputIsTouched) {
  const fs::path a = run_reload_cli("jobs2", 2);
  ASSERT_TRUE(fs::exists(a / "units"));
  const fs::path d = root() / "bad_from";
  fs::remove_all(d);
  fs::create_directories(d);
  const fs::path kept = d / "kept";
  fs::copy(a, kept, fs::copy_options::recursive);
  const std::string state = slurp(a / "state.ckpt");
  const fs::path cut = d / "cut.ckpt";
  spit(cut, state.substr(0, state.size() / 2));
  const auto before = file_tree(kept);
  for (const char* cmd : {"reload", "probe"}) {
    const fs::path log = d / (std::string(cmd) + ".log");
    EXPECT_EQ(polydem_rc(std::string(cmd) + " " + experiment().string() + " -q -j 1 -f -o " + kept.string() +
                             " --from " + cut.string(),
                         log),
              2)
        << slurp(log);
    EXPECT_NE(slurp(log).find(cut.string()), std::string::npos) << slurp(log);
    EXPECT_TRUE(file_tree(kept) == before) << cmd << ": the refused run changed " << kept;
  }
  // Another experiment (k_n doubled): the state's parameters are not the experiment's.
  const fs::path other = d / "other.toml";
  std::string text = slurp(experiment());
  const auto k = text.find("kn = 160e6");
  ASSERT_NE(k, std::string::npos);
  spit(other, text.replace(k, 10, "kn = 320e6"));
  const fs::path log = d / "other.log";
  EXPECT_EQ(polydem_rc("reload " + other.string() + " -q -j 1 -o " + (d / "other").string() + " --from " +
                           (a / "state.ckpt").string(),
                       log),
            2)
      << slurp(log);
  EXPECT_NE(slurp(log).find("material[0].kn"), std::string::npos) << slurp(log);
  EXPECT_FALSE(fs::exists(d / "other"));
}

// `--from FILE --resume` with the base state in DIR: FILE is not needed (the first run
// read it) and may be gone.
TEST(ReloadCli, ResumeNeedsNotTheFromFileAgain) {
  const fs::path a = run_reload_cli("jobs2", 2);
  const fs::path d = root() / "from_gone";
  fs::remove_all(d);
  fs::create_directories(d);
  const fs::path from = d / "from.ckpt";
  fs::copy_file(a / "state.ckpt", from);
  const std::string cmd =
      "reload " + experiment().string() + " -q -j 1 -o " + (d / "out").string() + " --from " + from.string();
  ASSERT_EQ(polydem_rc(cmd + " --stop-after-units 1", d / "first.log"), 137) << slurp(d / "first.log");
  fs::remove(from);
  ASSERT_EQ(polydem_rc(cmd + " --resume", d / "resume.log"), 0) << slurp(d / "resume.log");
  EXPECT_EQ(body(d / "out" / "reload.csv"), body(a / "reload.csv"));
}

// check_specimen_physics: the file's own values exactly, those that follow from the
// sample's mean mass (dt, gamma_n, gamma_t) up to round-off, since a sweep's samples (one
// file, seeds seed + k) differ there by an ulp or two and their states are fair --from
// inputs for that file (a review found sample 4 of the paper's sweep refused).
TEST(SpecimenPhysics, TheFilesValuesExactlyTheMassesRoundOffAllowed) {
  const polydem::ExperimentConfig cfg =
      polydem::load_experiment_from_string(polydem::test::tiny_reload_experiment_text(), "tiny.toml");
  for (int k = 0; k < 5; ++k) {
    const auto s = polydem::make_specimen(polydem::sample_config(cfg, k));
    EXPECT_NO_THROW(polydem::check_specimen_physics(*s, cfg, "state.ckpt")) << "sample " << k;
  }
  const auto s = polydem::make_specimen(cfg);
  const auto refused_key = [&](const polydem::ExperimentConfig& other) -> std::string {
    try {
      polydem::check_specimen_physics(*s, other, "state.ckpt");
    } catch (const polydem::InputError& e) {
      return e.key();
    }
    return "";
  };
  polydem::ExperimentConfig c = cfg;
  c.scene.settings.dt = std::nextafter(cfg.scene.settings.dt, 1.0);
  c.scene.materials[0].contact.gamma_n *= 1.0 + 1e-12;
  EXPECT_EQ(refused_key(c), "");  // round-off
  c = cfg;
  c.scene.settings.dt *= 1.0 + 1e-6;
  EXPECT_EQ(refused_key(c), "settings.dt");
  c = cfg;
  c.scene.materials[0].contact.gamma_t *= 1.01;
  EXPECT_EQ(refused_key(c), "material[0].gamma_t");
  c = cfg;
  c.scene.materials[0].contact.kn = std::nextafter(cfg.scene.materials[0].contact.kn, 0.0);
  EXPECT_EQ(refused_key(c), "material[0].kn");
  c = cfg;
  c.scene.materials[0].contact.mu = 0.3;
  EXPECT_EQ(refused_key(c), "material[0].mu");
  c = cfg;
  c.scene.materials[0].density += 1.0;
  EXPECT_EQ(refused_key(c), "material[0].density");
  c = cfg;
  c.scene.settings.gravity.y = -9.81;
  EXPECT_EQ(refused_key(c), "settings.gravity.y");
  c = cfg;
  c.scene.materials.push_back(c.scene.materials[0]);
  EXPECT_EQ(refused_key(c), "world.materials");
}
