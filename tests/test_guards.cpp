// Run-time guards (docs/reliability.md, issue 6 part 2): a run that goes unphysical
// stops with a SimulationError naming the grains, the time and the step; the commands
// leave a crash checkpoint and VTK snapshot and exit with code 3. One provoking scene
// or specimen per guard, then the experiment commands end to end.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "experiment_support.hpp"
#include "file_util.hpp"
#include "polydem/checkpoint.hpp"
#include "polydem/crash_report.hpp"
#include "polydem/input_error.hpp"
#include "polydem/parallel_units.hpp"
#include "polydem/probe.hpp"
#include "polydem/scene.hpp"
#include "polydem/specimen_checkpoint.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace polydem {
namespace {

using test::slurp;

double mean_diameter(const Grains& g) {
  double r = 0.0;
  for (double x : g.radius) r += x;
  return 2.0 * r / static_cast<double>(g.size());
}

// The grain farthest to the right (largest centroid x): on the membrane, with nothing
// beyond it, so an outward velocity (+x) meets no contact.
std::uint32_t rightmost(const Grains& g) {
  std::uint32_t best = 0;
  for (std::uint32_t i = 1; i < g.size(); ++i)
    if (g.position(i).x > g.position(best).x) best = i;
  return best;
}

void set_velocity(World& w, std::uint32_t i, Vec2 v) { w.grains.lin[i][1] = v * w.dt(); }  // Gear r_1 = dt v

void translate(World& w, std::uint32_t i, Vec2 d) {
  w.grains.lin[i][0] = w.grains.lin[i][0] + d;
  w.grains.update_world(i);
}

// The small experiment without boundary damping: the membrane's damping (Eq. 5, rate
// gamma_t ~ 1/(3 t_r)) stops a membrane grain within ~30 steps, which would test the
// damping, not the guard.
ExperimentConfig undamped_experiment() {
  ExperimentConfig cfg = test::small_experiment();
  cfg.membrane.gamma_b = 0.0;
  return cfg;
}

// ---------------------------------------------------------------- 1, 2: existing guards

Scene collision(const std::string& velocity_a, const std::string& velocity_b) {
  std::string text = slurp(fs::path(POLYDEM_SOURCE_DIR) / "examples/collision.toml");
  text = std::regex_replace(text, std::regex("velocity = \\[1\\.0, 0\\.0\\]"), "velocity = " + velocity_a);
  text = std::regex_replace(text, std::regex("velocity = \\[-1\\.0, 0\\.0\\]"), "velocity = " + velocity_b);
  return load_scene_from_string(text, "collision.toml");
}

// The library's own guard, whatever the input path: a World is not built with a material
// outside the scene file's ranges, nor with a runaway-overlap threshold outside (0, 1].
TEST(Guards, WorldRefusesParametersOutOfRange) {
  const auto build = [](Material m, double fraction) {
    Grains g;
    g.add(test::box({0.0, 0.0}, 0.01, 0.01), m.density, 0, Motion::Free, {}, 0.0, 1e-6);
    WorldSettings st;
    st.dt = 1e-6;
    st.max_overlap_fraction = fraction;
    World w(std::move(g), {m}, st);
  };
  const auto refusal = [&](Material m, double fraction) -> std::string {
    try {
      build(std::move(m), fraction);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(accepted)";
  };
  EXPECT_NO_THROW(build(test::elastic_material(), 1.0));
  Material m = test::elastic_material();
  m.contact.kt = m.contact.mu = m.contact.gamma_n = m.contact.gamma_t = 0.0;  // zero is in range for these
  EXPECT_NO_THROW(build(m, 0.25));
  const struct {
    double Material::*field;
    double ContactParams::*param;
    double value;
    const char* expected;
  } cases[] = {{&Material::density, nullptr, 0.0, "density must be > 0"},
               {nullptr, &ContactParams::kn, 0.0, "kn must be > 0"},
               {nullptr, &ContactParams::kn, std::numeric_limits<double>::infinity(), "kn must be > 0 and finite"},
               {nullptr, &ContactParams::kt, -1.0, "kt must be >= 0"},
               {nullptr, &ContactParams::mu, std::nan(""), "mu must be >= 0 and finite"},
               {nullptr, &ContactParams::gamma_n, -1.0, "gamma_n must be >= 0"},
               {nullptr, &ContactParams::gamma_t, -1.0, "gamma_t must be >= 0"}};
  for (const auto& c : cases) {
    Material bad = test::elastic_material();
    bad.name = "sand";
    if (c.field)
      bad.*c.field = c.value;
    else
      bad.contact.*c.param = c.value;
    const std::string what = refusal(bad, 0.25);
    EXPECT_NE(what.find(std::string("material 'sand': ") + c.expected), std::string::npos) << what;
  }
  for (double f : {0.0, -0.1, 1.01, std::nan("")})
    EXPECT_NE(refusal(test::elastic_material(), f).find("max_overlap_fraction"), std::string::npos) << f;
}

TEST(Guards, NonFiniteStateNamesTheGrain) {
  // Grain 1 gets a NaN velocity in the middle of the run (the scene reader refuses it):
  // the corrector's guard must name grain 1 only, at the step where it appeared.
  World w = build_world(collision("[1.0, 0.0]", "[-1.0, 0.0]"));
  w.run(10);
  w.grains.lin[1][1] = Vec2{std::numeric_limits<double>::quiet_NaN(), 0.0};
  try {
    w.run(10);
    FAIL() << "no SimulationError";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos) << e.what();
    EXPECT_EQ(e.grains(), std::vector<std::uint32_t>{1});
    EXPECT_EQ(e.step(), 11u);
    EXPECT_NEAR(e.time(), 11 * w.dt(), 1e-12 * w.dt());
  }
}

TEST(Guards, RunawayOverlapNamesBothGrains) {
  // Two 1 mm squares 10 um apart closing at 4 km/s: ~0.5 mm per step, far beyond
  // max_overlap_fraction (0.25) of the radius within two steps.
  World w = build_world(collision("[2000.0, 0.0]", "[-2000.0, 0.0]"));
  try {
    w.run(20);
    FAIL() << "no SimulationError";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("runaway overlap"), std::string::npos) << e.what();
    EXPECT_EQ(e.grains(), (std::vector<std::uint32_t>{0, 1}));
    EXPECT_LE(e.step(), 3u);
  }
}

// ---------------------------------------------------------------- 3: a grain leaves the membrane

TEST(Guards, GrainThrownOutOfTheMembraneIsNamed) {
  // An outer grain of the specimen (membrane at zero stress, no contacts: the sample is
  // shrunk by 1 %) is thrown outwards at 50 m/s, ~6 um per step. It carries membrane
  // vertices, so the membrane would follow it (rebuilt around it); the guard must stop
  // the run once its centroid is 3 mean diameters from every other grain's, and name it.
  const ExperimentConfig cfg = undamped_experiment();
  auto s = make_specimen(cfg);
  World& w = s->world;
  const std::uint32_t g = rightmost(w.grains);
  const Vec2 start = w.grains.position(g);
  set_velocity(w, g, {50.0, 0.0});
  const double d = mean_diameter(w.grains);
  try {
    w.run(5000);
    FAIL() << "no SimulationError: the grain flew " << w.grains.position(g).x - start.x << " m";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("left the membrane"), std::string::npos) << e.what();
    EXPECT_EQ(e.grains(), std::vector<std::uint32_t>{g});
    EXPECT_EQ(e.step(), w.step_count + 1) << "reported at the step being computed";
    EXPECT_NEAR(e.time(), w.time + w.dt(), 1e-9 * w.dt());
    // Caught at the first check (every rebuild_every steps) after the distance is passed:
    // the grain travelled at least 2 diameters (its neighbours were ~1 diameter away),
    // and not more than one check period beyond.
    const double travelled = w.grains.position(g).x - start.x;
    EXPECT_GT(travelled, 2.0 * d);
    EXPECT_LT(travelled, 3.0 * d + 50.0 * w.dt() * static_cast<double>(cfg.membrane.rebuild_every));
  }
}

TEST(Guards, GrainsJustOutsideTheMembraneDoNotTrigger) {
  // Rebuild lag: between checks a grain may lie outside the membrane; the membrane is
  // then rebuilt around it. That is normal and must not stop the run. The threshold is
  // 3 mean diameters from the nearest centroid: moved 1 diameter out it is fine, moved
  // 4 (1 + 3) out it is not.
  const ExperimentConfig cfg = undamped_experiment();
  auto s = make_specimen(cfg);
  World& w = s->world;
  const std::uint32_t g = rightmost(w.grains);
  const double d = mean_diameter(w.grains);
  const double dist = cfg.membrane.escape_diameters * d;
  EXPECT_TRUE(isolated_grains(w, dist).empty()) << "the prepared sample is one packing";
  translate(w, g, {1.0 * d, 0.0});
  EXPECT_TRUE(isolated_grains(w, dist).empty());
  translate(w, g, {3.0 * d, 0.0});
  EXPECT_EQ(isolated_grains(w, dist), std::vector<std::uint32_t>{g});
  EXPECT_THROW(s->membrane->check_escape(w), SimulationError);

  // Dynamically: the grain moves out ~1.5 diameters and stops there; its membrane
  // vertices follow it, the membrane is checked (and rebuilt where it no longer
  // encloses) every rebuild_every steps, and the run goes on.
  auto s2 = make_specimen(cfg);
  World& w2 = s2->world;
  const double x0 = w2.grains.position(g).x;
  set_velocity(w2, g, {50.0, 0.0});
  const auto steps = static_cast<std::uint64_t>(1.5 * d / (50.0 * w2.dt()));
  ASSERT_GT(steps, 2 * cfg.membrane.rebuild_every) << "several checks while it moves";
  EXPECT_NO_THROW(w2.run(steps));
  set_velocity(w2, g, {0.0, 0.0});
  EXPECT_NO_THROW(w2.run(10 * cfg.membrane.rebuild_every));
  EXPECT_GT(w2.grains.position(g).x - x0, 1.4 * d) << "it did move out";
  EXPECT_TRUE(s2->membrane->encloses(w2));
}

TEST(Guards, FarApartGrainsBuildAMembraneThenStopAsEscaped) {
  // Grains far apart are not a packing: the hull-then-dig construction still encloses
  // them (docs/membrane.md), and the escape guard stops the run at its first check,
  // naming every isolated grain.
  std::string text = slurp(test::small_experiment_path());
  text = std::regex_replace(text, std::regex("\\[sample\\][^\\[]*"), "");
  text += "\n[[grain]]\nbox = { center = [0.0, 0.0], width = 0.001, height = 0.001 }\n"
          "[[grain]]\nbox = { center = [0.02, 0.0], width = 0.001, height = 0.001 }\n"
          "[[grain]]\nbox = { center = [0.0205, 0.0011], width = 0.001, height = 0.001 }\n";
  const ExperimentConfig cfg = load_experiment_from_string(text, "far.toml");
  ASSERT_EQ(cfg.scene.grains.size(), 3u);
  auto s = make_specimen(cfg);
  EXPECT_TRUE(s->membrane->encloses(s->world));
  EXPECT_GT(s->membrane->area(s->world), 0.0);
  try {
    s->world.run(2 * cfg.membrane.rebuild_every);
    FAIL() << "no SimulationError";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("left the membrane"), std::string::npos) << e.what();
    EXPECT_EQ(e.grains(), std::vector<std::uint32_t>{0}) << "grains 1 and 2 are neighbours";
  }
}

// ---------------------------------------------------------------- 4: a membrane that cannot be built

TEST(Guards, MembraneThatCannotBeBuiltIsASimulationError) {
  const ExperimentConfig cfg = test::small_experiment();
  {
    // A grain whose vertices went non-finite: that grain is named.
    auto s = make_specimen(cfg);
    Grains& g = s->world.grains;
    for (std::uint32_t k = g.vert_offset[5]; k < g.vert_offset[6]; ++k)
      g.world_vertices[k].y = std::numeric_limits<double>::infinity();
    try {
      s->membrane->rebuild(s->world);
      FAIL() << "no SimulationError";
    } catch (const SimulationError& e) {
      EXPECT_NE(std::string(e.what()).find("membrane cannot be built"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos) << e.what();
      EXPECT_EQ(e.grains(), std::vector<std::uint32_t>{5});
    }
  }
  {
    // Every vertex on one line (the packing flattened): no polygon encloses it; no
    // single grain is at fault, so all are named.
    auto s = make_specimen(cfg);
    Grains& g = s->world.grains;
    for (Vec2& x : g.world_vertices) x.y = 0.0;
    try {
      s->membrane->rebuild(s->world);
      FAIL() << "no SimulationError";
    } catch (const SimulationError& e) {
      EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
      EXPECT_EQ(e.grains().size(), g.size());
    }
  }
  {
    // One grain is a valid membrane (the grain itself): not an error.
    std::string text = slurp(test::small_experiment_path());
    text = std::regex_replace(text, std::regex("\\[sample\\][^\\[]*"), "");
    text += "\n[[grain]]\nvertices = [[0.0, 0.0], [0.001, 0.0], [0.0, 0.001]]\n";
    const ExperimentConfig one = load_experiment_from_string(text, "one.toml");
    auto s = make_specimen(one);
    EXPECT_EQ(s->membrane->membrane().vertices.size(), 3u);
  }
}

// ---------------------------------------------------------------- 5: time step checked at start

TEST(Guards, ExperimentTimeStepAboveTheStableLimitIsRefused) {
  // The experiment's scene part goes through the scene validation: dt above
  // 2/sqrt(2 k_n/m_min) is refused with the file and the key.
  const std::string text = slurp(test::small_experiment_path());
  for (const auto& [from, to, key] :
       {std::tuple{"dt_factor = 0.03", "dt_factor = 5.0", "simulation.dt_factor"},
        std::tuple{"dt_factor = 0.03", "dt = 1e-3", "simulation.dt"}}) {
    const std::string bad = std::regex_replace(text, std::regex(from), to);
    try {
      load_experiment_from_string(bad, "bad.toml");
      FAIL() << key << ": accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "bad.toml");
      EXPECT_EQ(e.key(), key);
      EXPECT_NE(e.reason().find("critical time step"), std::string::npos) << e.what();
    }
  }
}

TEST(Guards, PathPointsOutOfRangeAreRefusedWithTheKey) {
  // [path]: each point is a pair of finite numbers with sigma1, sigma3 >= 0 and a pressure
  // p = (sigma1 + sigma3) / 2 of at most 0.05 k_n, the bound of p0 and of the sweep's
  // pressures. A point above it (here p = 1e300, or p = 0.0503 k_n with k_n = 160 MPa of
  // the small experiment) used to pass and stop the run as unphysical after its
  // preparation (exit 3).
  const std::string text = slurp(test::small_experiment_path());
  const ExperimentConfig ok =
      load_experiment_from_string(text + "\n[path]\nsigma = [[8e6, 8e6], [15e6, 1e6]]\n", "ok.toml");
  ASSERT_EQ(ok.scene.materials.at(0).contact.kn, 160e6) << "the cases below assume k_n = 160 MPa";
  EXPECT_EQ(ok.path_spec.points.at(0).sigma1, 8e6);   // p = 0.05 k_n itself is allowed,
  EXPECT_EQ(ok.path_spec.points.at(1).sigma1, 15e6);  // and sigma1 above it at that p
  for (const auto& [table, key, why] : {
           std::tuple{"pq = [[1e300, 0.0]]", "path.pq", "must be <= 0.05 k_n"},
           std::tuple{"sigma = [[16.1e6, 0.0]]", "path.sigma", "must be <= 0.05 k_n"},
           std::tuple{"pq_over_p0 = [[1.0, 0.2], [60.0, 0.0]]", "path.pq_over_p0", "pq_over_p0[1]"},
           std::tuple{"sigma_over_p0 = [[1.0, -0.5]]", "path.sigma_over_p0", "must be >= 0"},
           std::tuple{"pq = [[1.0, 1.1]]", "path.pq", "must be >= 0"},
           std::tuple{"sigma = [[1.0, nan]]", "path.sigma", "two finite numbers"},
           std::tuple{"sigma = []", "path.sigma", "at least one point"},
           std::tuple{"sigma = [[1.0, 1.0]]\npq = [[1.0, 0.0]]", "path.sigma", "give one of"},
       }) {
    try {
      load_experiment_from_string(text + "\n[path]\n" + table + "\n", "bad.toml");
      FAIL() << table << ": accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "bad.toml") << table;
      EXPECT_EQ(e.key(), key) << table << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << table << ": " << e.what();
    }
  }
}

// ---------------------------------------------------------------- 6: errors in parallel units

TEST(Guards, ParallelUnitsRethrowTheLowestFailingIndex) {
  // Units 3 and 7 fail; unit 7 fails fast and unit 3 slowly, so with 4 threads unit 7
  // usually fails first in time. Whatever the timing, unit 3's error must come out, and
  // no unit above 3 may start after 3 has failed with one thread.
  for (int jobs : {1, 2, 4}) {
    std::vector<int> ran(10, 0);
    try {
      run_units(10, jobs, [&](std::size_t k) {
        ran[k] = 1;
        if (k == 3) {
          volatile double x = 0;
          for (int i = 0; i < 2000000; ++i) x = x + 1.0;
          throw std::runtime_error("unit 3");
        }
        if (k == 7) throw std::runtime_error("unit 7");
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), "unit 3") << "jobs = " << jobs;
    }
    for (int k = 0; k <= 3; ++k) EXPECT_TRUE(ran[k]) << "unit " << k << " below the failure must run";
    if (jobs == 1) {
      for (int k = 4; k < 10; ++k) EXPECT_FALSE(ran[k]) << "unit " << k << " started after the failure";
    }
  }
}

TEST(Guards, ProbeErrorCarriesTheFailingCopyOfTheSpecimen) {
  // Every probe copies a base whose grain g flies off: the probes fail in the escape
  // guard. The error must propagate (not become a "failed probe" silently) and carry the
  // probe's own specimen, in its failing state, for the diagnosis.
  const ExperimentConfig cfg = undamped_experiment();
  auto base = make_specimen(cfg);
  const std::uint32_t g = rightmost(base->world.grains);
  set_velocity(base->world, g, {200.0, 0.0});
  for (int jobs : {1, 3}) {
    try {
      run_probes(*base, cfg, probe_directions(4), 1.0, jobs);
      FAIL() << "no SimulationError";
    } catch (const SpecimenError& e) {
      EXPECT_EQ(e.grains(), std::vector<std::uint32_t>{g});
      ASSERT_NE(e.specimen(), nullptr);
      EXPECT_EQ(e.specimen()->world.step_count + 1, e.step());
      EXPECT_EQ(base->world.step_count, 0u) << "the base is not modified";
      // The diagnosis of that copy loads back as a specimen.
      const fs::path dir = fs::path(POLYDEM_BINARY_DIR) / ("test_guards_probe_" + std::to_string(jobs));
      fs::remove_all(dir);
      const CrashReport r = write_crash_report(dir.string(), e, nullptr, experiment_run_info(cfg, "test"));
      EXPECT_TRUE(r.failure.empty()) << r.failure;
      EXPECT_EQ(r.files.size(), 4u);
      auto back = restore_specimen(read_checkpoint((dir / kCrashCheckpoint).string()), cfg, "crash.ckpt");
      EXPECT_EQ(back->world.step_count, e.specimen()->world.step_count);
      EXPECT_EQ(back->world.grains.position(g), e.specimen()->world.grains.position(g));
    }
  }
}

// ---------------------------------------------------------------- the commands, end to end

// An empty directory under the build tree for one test.
fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(POLYDEM_BINARY_DIR) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

int run_cli(const std::string& args, const std::string& log_name, std::string* out) {
  const fs::path log = fs::path(POLYDEM_BINARY_DIR) / (log_name + ".log");
  const int rc =
      std::system((std::string(POLYDEM_BINARY_DIR) + "/polydem " + args + " > " + log.string() + " 2>&1").c_str());
  *out = slurp(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The small experiment plus grain 64 beside its right side, thrown outwards at 200 m/s
// ("absurd but accepted" input), without boundary damping (see undamped_experiment):
// the preparation's membrane cannot hold it and the escape guard fires in ~200 steps.
std::string escaping_experiment(const std::string& extra = "") {
  std::string text = slurp(test::small_experiment_path());
  text = std::regex_replace(text, std::regex("theta_th_deg = 45\\.0"), "theta_th_deg = 45.0\ngamma_b = 0.0");
  return text + extra +
         "\n[[grain]]\nbox = { center = [0.0095, 0.004], width = 0.0008, height = 0.0008 }\n"
         "velocity = [200.0, 0.0]\n";
}

TEST(GuardsCli, ExperimentCommandStopsWithDiagnosisAndExitCode3) {
  const fs::path dir = fresh_dir("test_guards_cli");
  const fs::path exp = dir / "escape.toml";
  std::ofstream(exp) << escaping_experiment("\n[path]\npq_over_p0 = [[1.0, 0.2]]\n");
  const fs::path out_dir = dir / "biaxial";
  std::string out;
  ASSERT_EQ(run_cli("biaxial " + exp.string() + " -o " + out_dir.string() + " -q", "test_guards_biaxial", &out), 3)
      << out;
  EXPECT_NE(out.find("grain left the membrane"), std::string::npos) << out;
  EXPECT_NE(out.find("(grains 64;"), std::string::npos) << "names the grain: " << out;
  EXPECT_TRUE(std::regex_search(out, std::regex("t = [0-9.e-]+ s, step [0-9]+\\)"))) << "time and step: " << out;
  for (const char* f : {kCrashCheckpoint, kCrashGrains, kCrashContacts, kCrashMembrane})
    EXPECT_TRUE(fs::exists(out_dir / f)) << f;
  const nlohmann::json j = nlohmann::json::parse(slurp(out_dir / "run.json"));
  EXPECT_EQ(j["status"], "failed");
  EXPECT_EQ(j["error"]["grains"], nlohmann::json::array({64}));
  EXPECT_EQ(j["error"]["diagnosis"].size(), 4u);
  EXPECT_FALSE(j["parameters"].empty()) << "run.json keeps the run's parameters";
  // The crash checkpoint is a specimen checkpoint of the failing state: it loads back,
  // with grain 64 far from the sample.
  const ExperimentConfig cfg = load_experiment(exp.string());
  auto s = restore_specimen(read_checkpoint((out_dir / kCrashCheckpoint).string()), cfg, "crash.ckpt");
  EXPECT_EQ(s->world.step_count + 1, j["error"]["step"].get<std::uint64_t>());
  EXPECT_GT(s->world.grains.position(64).x, 0.008 + 2.0 * mean_diameter(s->world.grains));
  EXPECT_EQ(s->world.grains.size(), 65u);

  // The other commands that prepare a state stop the same way.
  for (const char* cmd : {"prepare", "path"}) {
    const fs::path d = dir / cmd;
    EXPECT_EQ(run_cli(std::string(cmd) + " " + exp.string() + " -o " + d.string() + " -q", "test_guards_cmd", &out), 3)
        << cmd << ": " << out;
    EXPECT_NE(out.find("(grains 64;"), std::string::npos) << cmd << ": " << out;
    EXPECT_TRUE(fs::exists(d / kCrashCheckpoint)) << cmd;
    EXPECT_TRUE(fs::exists(d / kCrashMembrane)) << cmd;
    EXPECT_EQ(nlohmann::json::parse(slurp(d / "run.json"))["status"], "failed") << cmd;
  }

  // `polydem probe` and `reload --from` the crash checkpoint: the units run on 2
  // threads, each one fails in the guard; the command stops the same way, with the
  // diagnosis of the lowest-indexed unit's copy in its own directory.
  for (const char* cmd : {"probe", "reload"}) {
    const fs::path d = dir / cmd;
    ASSERT_EQ(run_cli(std::string(cmd) + " " + exp.string() + " -o " + d.string() + " -q -j 2 --from " +
                          (out_dir / kCrashCheckpoint).string(),
                      "test_guards_cmd", &out),
              3)
        << cmd << ": " << out;
    EXPECT_NE(out.find("(grains 64;"), std::string::npos) << cmd << ": " << out;
    EXPECT_TRUE(fs::exists(d / kCrashMembrane)) << cmd;
    EXPECT_EQ(nlohmann::json::parse(slurp(d / "run.json"))["status"], "failed") << cmd;
    auto p = restore_specimen(read_checkpoint((d / kCrashCheckpoint).string()), cfg, "crash.ckpt");
    EXPECT_GT(p->world.step_count, s->world.step_count) << cmd << ": the unit's state, not the base's";
  }
}

TEST(GuardsCli, SweepUnitFailsWithItsOwnDiagnosis) {
  // The sweep records a failed unit and goes on (a legitimate design for a grid of
  // states); the unit directory keeps the crash files and summary.json the error.
  const fs::path dir = fresh_dir("test_guards_sweep");
  const fs::path exp = dir / "escape.toml";
  std::ofstream(exp) << escaping_experiment("\n[sweep]\np_over_p0 = [1.0]\nq_over_p = [0.0]\nsamples = 1\n");
  std::string out;
  ASSERT_EQ(run_cli("sweep " + exp.string() + " -o " + (dir / "out").string() + " -q -j 1", "test_guards_sweep", &out), 0)
      << out;
  const fs::path unit = dir / "out/units/0_1_0";
  const nlohmann::json j = nlohmann::json::parse(slurp(unit / "summary.json"));
  EXPECT_EQ(j["status"], "failed");
  EXPECT_NE(j["failure_reason"].get<std::string>().find("left the membrane"), std::string::npos) << j.dump();
  EXPECT_EQ(j["error"]["grains"], nlohmann::json::array({64}));
  EXPECT_TRUE(fs::exists(unit / kCrashCheckpoint));
  EXPECT_TRUE(fs::exists(unit / kCrashGrains));
  const ExperimentConfig cfg = load_experiment(exp.string());
  EXPECT_NO_THROW(restore_specimen(read_checkpoint((unit / kCrashCheckpoint).string()), cfg, "crash.ckpt"));
}

TEST(GuardsCli, ExperimentTimeStepTooLargeExitsWith2NamingFileAndKey) {
  const fs::path dir = fresh_dir("test_guards_dt");
  const fs::path exp = dir / "dt.toml";
  std::ofstream(exp) << std::regex_replace(slurp(test::small_experiment_path()), std::regex("dt_factor = 0.03"),
                                           "dt_factor = 5.0");
  std::string out;
  EXPECT_EQ(run_cli("biaxial " + exp.string() + " -o " + (dir / "out").string() + " -q", "test_guards_dt", &out), 2)
      << out;
  EXPECT_NE(out.find(exp.string() + ":"), std::string::npos) << out;
  EXPECT_NE(out.find("simulation.dt_factor"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "out/run.json")) << "nothing written on bad input";
}

}  // namespace
}  // namespace polydem
