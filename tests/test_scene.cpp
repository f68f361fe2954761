// Scene files: examples load, malformed scenes are refused with the right file, line and
// key, and the program exits with code 2 on bad input without touching earlier outputs.
#include "file_util.hpp"
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "polydem/input_error.hpp"
#include "polydem/scene.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace polydem;

namespace {

fs::path temp_dir(const std::string& name) { return polydem::test::fresh_dir("test_scene_tmp", name); }

std::string write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p.string();
}

using polydem::test::slurp;  // file_util.hpp

int run_cli(const std::string& args) {
  const std::string cmd = std::string(POLYDEM_BINARY_DIR) + "/polydem " + args + " >/dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// A valid scene; line numbers matter for the table below.
const char* kValid = R"([simulation]
dt = 1e-7
steps = 10
[[material]]
name = "m"
[[grain]]
box = { center = [0.0, 0.0], width = 0.001, height = 0.001 }
)";

}  // namespace

TEST(Scene, EveryExampleLoadsAndBuilds) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(POLYDEM_SOURCE_DIR) / "examples")) {
    if (e.path().extension() != ".toml") continue;
    SCOPED_TRACE(e.path().string());
    const Scene s = load_scene(e.path().string());
    const World w = build_world(s);
    EXPECT_EQ(w.grains.size(), s.grains.size());
    EXPECT_GT(s.steps, 0u);
    EXPECT_GT(s.t_s, 0.0);
    EXPECT_LT(s.settings.dt, w.critical_time_step());
    EXPECT_GE(s.output.every, 1u);
    ++n;
  }
  EXPECT_GE(n, 5);
}

TEST(Scene, ValidSceneResolvesDefaults) {
  const Scene s = load_scene_from_string(kValid, "valid.toml");
  ASSERT_EQ(s.materials.size(), 1u);
  const Material& m = s.materials[0];
  EXPECT_EQ(m.name, "m");
  EXPECT_EQ(m.density, 2600.0);
  EXPECT_EQ(m.contact.kn, 160e6);
  EXPECT_DOUBLE_EQ(m.contact.kt, 0.33 * 160e6);
  EXPECT_EQ(m.contact.mu, 0.25);
  // Paper: t_r / t_s = 0.1, gamma_t / gamma_n = 0.33, t_s = sqrt(m0 / k_n).
  const double m0 = 2600.0 * 1e-6;
  EXPECT_NEAR(s.mean_free_mass, m0, 1e-15);
  EXPECT_NEAR(s.t_s, std::sqrt(m0 / 160e6), 1e-18);
  EXPECT_NEAR(m.contact.gamma_n, 1.0 / (0.1 * s.t_s), 1e-6 * m.contact.gamma_n);
  EXPECT_NEAR(m.contact.gamma_t, 0.33 * m.contact.gamma_n, 1e-6 * m.contact.gamma_n);
  EXPECT_EQ(s.steps, 10u);
  EXPECT_EQ(s.settings.dt, 1e-7);
  EXPECT_NEAR(s.dt_factor, 1e-7 / s.t_s, 1e-12);
}

TEST(Scene, DtFactorAndDuration) {
  const Scene s = load_scene_from_string(R"([simulation]
dt_factor = 0.05
duration = 1e-5
[[grain]]
regular = { sides = 4, radius = 0.001 }
)",
                                         "f.toml");
  EXPECT_NEAR(s.settings.dt, 0.05 * s.t_s, 1e-20);
  EXPECT_EQ(s.steps, static_cast<std::uint64_t>(std::ceil(1e-5 / s.settings.dt)));
  EXPECT_EQ(s.materials[0].name, "default");
}

TEST(Scene, SampleFromGeneratorAndOrigin) {
  const Scene s = load_scene_from_string(R"([simulation]
steps = 1
[sample]
nx = 3
ny = 2
width = 0.003
height = 0.002
origin = [1.0, 2.0]
)",
                                         "s.toml");
  ASSERT_EQ(s.grains.size(), 6u);
  for (const GrainSpec& g : s.grains)
    for (Vec2 v : g.vertices) {
      EXPECT_GE(v.x, 1.0 - 1e-12);
      EXPECT_GE(v.y, 2.0 - 1e-12);
    }
  EXPECT_EQ(s.sample.generator.seed, 1u);  // the scene seed
}

struct BadCase {
  const char* name;
  std::string text;
  int line;
  const char* key;
};

TEST(Scene, MalformedScenesAreRefusedWithFileLineAndKey) {
  const std::string grain = "[[grain]]\nbox = { center = [0.0, 0.0], width = 0.001, height = 0.001 }\n";
  const std::string sim = "[simulation]\ndt = 1e-7\nsteps = 10\n";
  const std::vector<BadCase> cases = {
      {"unknown_key", "[simulation]\ndt = 1e-7\nsteps = 10\nsteps_per_frame = 3\n" + grain, 4,
       "simulation.steps_per_frame"},
      {"unknown_top_key", sim + "[simulaton]\n" + grain, 4, "simulaton"},
      {"unknown_material_key", sim + "[[material]]\nname = \"a\"\n[[material]]\nname = \"b\"\nknn = 1e6\n" + grain, 8,
       "material[1].knn"},
      {"unknown_inline_key",
       sim + "[[grain]]\nbox = { center = [0.0, 0.0], width = 0.001, height = 0.001, radius = 1 }\n", 5,
       "grain[0].box.radius"},
      {"wrong_type", sim + "[[material]]\nkn = \"stiff\"\n" + grain, 5, "material[0].kn"},
      {"wrong_type_integer", "[simulation]\ndt = 1e-7\nsteps = 10.5\n" + grain, 3, "simulation.steps"},
      {"negative_kn", sim + "[[material]]\nname = \"m\"\nkn = -160e6\n" + grain, 6, "material[0].kn"},
      {"negative_mu", sim + "[[material]]\nmu = -0.1\n" + grain, 5, "material[0].mu"},
      {"zero_dt", "[simulation]\nsteps = 10\ndt = 0.0\n" + grain, 3, "simulation.dt"},
      {"negative_dt", "[simulation]\nsteps = 10\ndt = -1e-7\n" + grain, 3, "simulation.dt"},
      {"zero_nx", sim + "[sample]\nny = 4\nnx = 0\n", 6, "sample.nx"},
      {"nan_density", sim + "[[material]]\ndensity = nan\n" + grain, 5, "material[0].density"},
      {"inf_gravity", "[simulation]\ndt = 1e-7\nsteps = 10\ngravity = [0.0, -inf]\n" + grain, 4, "simulation.gravity"},
      {"clockwise_polygon", sim + "[[grain]]\nvertices = [[0.0, 0.0], [0.0, 0.001], [0.001, 0.001], [0.001, 0.0]]\n", 5,
       "grain[0].vertices"},
      {"nonconvex_polygon",
       sim + grain + "[[grain]]\nvertices = [[0.0, 0.0], [0.002, 0.0], [0.0005, 0.0005], [0.0, 0.002]]\n", 7,
       "grain[1].vertices"},
      {"degenerate_polygon", sim + "[[grain]]\nvertices = [[0.0, 0.0], [0.001, 0.0], [0.002, 0.0]]\n", 5,
       "grain[0].vertices"},
      {"unknown_material", sim + "[[material]]\nname = \"sand\"\n" + grain + "material = \"sadn\"\n", 8,
       "grain[0].material"},
      {"bad_motion", sim + grain + "motion = \"floating\"\n", 6, "grain[0].motion"},
      {"dt_above_critical", "[simulation]\ndt = 1e-4\nsteps = 10\n" + grain, 2, "simulation.dt"},
      {"dt_factor_above_critical", "[simulation]\nsteps = 10\ndt_factor = 2.0\n" + grain, 3, "simulation.dt_factor"},
      // Fuzzing finding: dt_factor * t_s underflowed to 0 and the World threw std::invalid_argument.
      {"dt_factor_underflows", "[simulation]\nsteps = 10\ndt_factor = 5e-324\n" + grain, 3, "simulation.dt_factor"},
      // Fuzzing finding: a ratio that overflows a derived parameter to inf reached World,
      // which threw std::invalid_argument.
      {"kt_overflows", sim + "[[material]]\nkt_over_kn = 0.331e308\n" + grain, 5, "material[0].kt_over_kn"},
      {"gamma_n_overflows", sim + "[[material]]\ntr_over_ts = 1e-320\n" + grain, 5, "material[0].tr_over_ts"},
      {"gamma_t_overflows", sim + "[[material]]\ntr_over_ts = 1e-300\ngammat_over_gamman = 1e300\n" + grain, 6,
       "material[0].gammat_over_gamman"},
      {"both_dt_and_factor", "[simulation]\ndt = 1e-7\ndt_factor = 0.05\nsteps = 10\n" + grain, 3,
       "simulation.dt_factor"},
      {"no_length", "[simulation]\ndt = 1e-7\n" + grain, 1, "simulation"},
      {"shrink_above_one", sim + "[sample]\nnx = 2\nny = 2\nshrink = 1.5\n", 7, "sample.shrink"},
      {"material_not_array", sim + "[material]\nname = \"x\"\n" + grain, 4, "material"},
      {"syntax_error", sim + "[[grain]\n", 4, "(syntax)"},
  };
  const fs::path dir = temp_dir("malformed");
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = write(dir / (std::string(c.name) + ".toml"), c.text);
    try {
      (void)load_scene(path);
      ADD_FAILURE() << "accepted:\n" << c.text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.line(), c.line) << e.what();
      EXPECT_EQ(e.key(), c.key) << e.what();
      EXPECT_FALSE(e.reason().empty());
      EXPECT_EQ(std::string(e.what()), path + ":" + std::to_string(c.line) + ": " + c.key + ": " + e.reason());
    }
  }
}

TEST(Scene, MissingFileIsAnInputError) {
  EXPECT_THROW((void)load_scene("/nonexistent/scene.toml"), InputError);
}

TEST(Scene, SampleFileResolvesRelativeToTheScene) {
  const fs::path dir = temp_dir("samplefile");
  ASSERT_EQ(run_cli("generate --nx 3 --ny 3 --width 0.003 --height 0.003 --shrink 0.9 -o " +
                    (dir / "s.txt").string()),
            0);
  const std::string scene = write(dir / "scene.toml", "[simulation]\nsteps = 1\n[sample]\nfile = \"s.txt\"\n");
  const Scene s = load_scene(scene);
  EXPECT_EQ(s.grains.size(), 9u);
  EXPECT_EQ(s.sample.source, SampleSpec::Source::File);
  // A generator option next to file is refused.
  const std::string bad = write(dir / "bad.toml", "[simulation]\nsteps = 1\n[sample]\nfile = \"s.txt\"\nnx = 3\n");
  try {
    (void)load_scene(bad);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "sample.nx");
    EXPECT_EQ(e.line(), 5);
  }
  // generate refuses to overwrite without --force.
  EXPECT_EQ(run_cli("generate --nx 3 --ny 3 -o " + (dir / "s.txt").string()), 2);
  EXPECT_EQ(run_cli("generate --nx 0 -o " + (dir / "t.txt").string()), 2);
  EXPECT_FALSE(fs::exists(dir / "t.txt"));
}

TEST(Cli, BadInputExitsWith2AndLeavesOutputsUntouched) {
  const fs::path dir = temp_dir("cli");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  write(out / "run.json", "{\"earlier\": true}\n");
  write(out / "energy.csv", "earlier\n");
  const std::string bad = write(dir / "bad.toml", std::string(kValid) + "[[material]]\nkn = -1.0\n");
  EXPECT_EQ(run_cli("run " + bad + " -o " + out.string()), 2);
  EXPECT_EQ(run_cli("run " + bad + " -o " + out.string() + " --force"), 2);  // bad input: never written
  EXPECT_EQ(run_cli("run " + (dir / "missing.toml").string() + " -o " + out.string()), 2);
  EXPECT_EQ(run_cli("run"), 2);                                    // missing argument
  EXPECT_EQ(run_cli("run " + bad + " --threads nope"), 2);          // CLI parse error
  EXPECT_EQ(run_cli("frobnicate"), 2);                              // unknown sub-command
  // A good scene into a directory holding an earlier run is refused without --force.
  const std::string good = write(dir / "good.toml", kValid);
  EXPECT_EQ(run_cli("run " + good + " -o " + out.string()), 2);
  EXPECT_EQ(slurp(out / "run.json"), "{\"earlier\": true}\n");
  EXPECT_EQ(slurp(out / "energy.csv"), "earlier\n");
  // With --force it runs and replaces the earlier run.
  EXPECT_EQ(run_cli("run " + good + " -o " + out.string() + " --force --quiet"), 0);
  EXPECT_NE(slurp(out / "run.json").find("\"status\": \"completed\""), std::string::npos);
  EXPECT_NE(slurp(out / "run.json").find("\"state_hash\""), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "contacts.csv"));
  EXPECT_TRUE(fs::exists(out / "good_grains.pvd"));
  EXPECT_EQ(run_cli("--help"), 0);
  EXPECT_EQ(run_cli("--version"), 0);
}

TEST(Cli, SameSceneSameHashWhateverTheThreadCount) {
  POLYDEM_SKIP_WITHOUT_THREADS();
  const fs::path dir = temp_dir("hash");
  const std::string scene = (fs::path(POLYDEM_SOURCE_DIR) / "examples" / "collision.toml").string();
  auto hash_of = [&](const std::string& sub, int threads) {
    const fs::path log = dir / (sub + ".log");
    const std::string cmd = std::string(POLYDEM_BINARY_DIR) + "/polydem run " + scene + " -q -o " +
                            (dir / sub).string() + " --threads " + std::to_string(threads) + " > " + log.string();
    EXPECT_EQ(std::system(cmd.c_str()), 0);
    return slurp(log);
  };
  const std::string a = hash_of("t1", 1), b = hash_of("t4", 4);
  EXPECT_NE(a.find("state hash: "), std::string::npos);
  EXPECT_EQ(a, b);
}

TEST(Scene, CollisionExampleConservesMomentumAndEnergy) {
  const Scene s = load_scene((fs::path(POLYDEM_SOURCE_DIR) / "examples" / "collision.toml").string());
  World w = build_world(s);
  const double k0 = w.energies.kinetic();
  w.run(s.steps);
  const double dt = w.dt();
  Vec2 p;
  for (std::size_t i = 0; i < w.grains.size(); ++i) p += w.grains.velocity(i, dt) * w.grains.mass[i];
  EXPECT_NEAR(p.x, 0.0, 1e-12);
  EXPECT_NEAR(p.y, 0.0, 1e-12);
  // The grains separated: all energy is kinetic again.
  EXPECT_EQ(w.energies.elastic(), 0.0);
  EXPECT_NEAR(w.energies.kinetic(), k0, 1e-3 * k0);
  EXPECT_LT(w.grains.velocity(0, dt).x, 0.0);  // rebounded
}

// Parser robustness (practices.md: fuzz the input parsers): deterministic byte mutations
// of every example either load or fail with InputError, never anything else.
TEST(Scene, MutatedExamplesLoadOrFailWithInputError) {
  std::uint64_t state = 0x9e3779b97f4a7c15ull;
  auto next = [&] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  const char alphabet[] = "[]{}=,.\"-+0123456789eE#\n aznfi_";
  int loaded = 0, refused = 0;
  for (const auto& e : fs::directory_iterator(fs::path(POLYDEM_SOURCE_DIR) / "examples")) {
    if (e.path().extension() != ".toml") continue;
    const std::string original = slurp(e.path());
    for (int k = 0; k < 150; ++k) {
      std::string t = original;
      const int edits = 1 + static_cast<int>(next() % 3);
      for (int m = 0; m < edits; ++m) {
        const std::size_t pos = next() % t.size();
        switch (next() % 3) {
          case 0: t[pos] = alphabet[next() % (sizeof(alphabet) - 1)]; break;
          case 1: t.erase(pos, 1 + next() % 8); break;
          default: t.insert(pos, 1, alphabet[next() % (sizeof(alphabet) - 1)]);
        }
        if (t.empty()) t.push_back('x');  // (not t = "x": a GCC 12 -Wrestrict false positive)
      }
      try {
        const Scene s = load_scene_from_string(t, e.path().string());
        if (s.grains.size() < 2000) (void)build_world(s);
        ++loaded;
      } catch (const InputError&) {
        ++refused;
      } catch (const std::exception& x) {
        ADD_FAILURE() << "non-InputError exception: " << x.what() << "\n--- scene ---\n" << t;
      }
    }
  }
  EXPECT_GT(refused, 0);
  EXPECT_GT(loaded, 0);
}
