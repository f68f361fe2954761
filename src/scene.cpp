// Scene files: TOML (toml++), schema in docs/scene-format.md. Everything is validated and
// resolved here, before a run writes anything.
#include "polydem/scene.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <stdexcept>

#include <toml++/toml.h>

#include "toml_table.hpp"

#include "polydem/input_error.hpp"
#include "polydem/material.hpp"
#include "polydem/polygon.hpp"
#include "polydem/read_file.hpp"
#include "polydem/sample_io.hpp"

namespace polydem {

namespace {

using detail::line_of;
using detail::Tab;
using detail::table_array;
using detail::type_name;

// Material as read, before the damping (which may depend on t_s) is resolved.
struct MaterialInput {
  Material m;
  std::optional<double> tr_over_ts;   // damping from the paper's ratio
  double gammat_over_gamman = 0.33;
  bool gamma_t_given = false;
  int line = 1;
  std::string prefix;
  // The key (and its line) each derived parameter comes from, for material_range_error's
  // refusals: "kt" or "kt_over_kn", "gamma_n" or "tr_over_ts", "gamma_t" or
  // "gammat_over_gamman".
  struct Source {
    std::string key;
    int line = 1;
  };
  Source kt_from, gamma_n_from, gamma_t_from;
};

MaterialInput read_material(const Tab& t, std::size_t index) {
  t.allow({"name", "density", "kn", "kt", "kt_over_kn", "mu", "gamma_n", "gamma_t", "tr_over_ts", "gammat_over_gamman"});
  MaterialInput in;
  in.line = t.line();
  in.prefix = t.prefix();
  in.m.name = t.string("name").value_or(index == 0 ? "default" : "material" + std::to_string(index));
  if (in.m.name.empty()) t.fail("name", "must not be empty");
  in.m.density = t.positive("density", 2600.0);
  ContactParams& c = in.m.contact;
  c.kn = t.positive("kn", 160e6);
  if (t.has("kt") && t.has("kt_over_kn")) t.fail("kt_over_kn", "give either kt or kt_over_kn, not both");
  if (t.has("kt")) c.kt = t.non_negative("kt", 0.0);
  else c.kt = t.non_negative("kt_over_kn", 0.33) * c.kn;
  const auto source = [&t](const char* given, const char* ratio) {
    const char* key = t.has(given) ? given : ratio;
    return MaterialInput::Source{key, t.line(key)};
  };
  in.kt_from = source("kt", "kt_over_kn");
  in.gamma_n_from = source("gamma_n", "tr_over_ts");
  in.gamma_t_from = source("gamma_t", "gammat_over_gamman");
  c.mu = t.non_negative("mu", 0.25);
  if (t.has("gamma_n") && t.has("tr_over_ts")) t.fail("tr_over_ts", "give either gamma_n or tr_over_ts, not both");
  if (t.has("gamma_t") && t.has("gammat_over_gamman"))
    t.fail("gammat_over_gamman", "give either gamma_t or gammat_over_gamman, not both");
  in.gammat_over_gamman = t.non_negative("gammat_over_gamman", 0.33);
  if (t.has("gamma_n")) {
    c.gamma_n = t.non_negative("gamma_n", 0.0);
  } else {
    in.tr_over_ts = t.positive("tr_over_ts", 0.1);  // paper: t_r / t_s = 0.1
  }
  if (t.has("gamma_t")) {
    c.gamma_t = t.non_negative("gamma_t", 0.0);
    in.gamma_t_given = true;
  }
  return in;
}

Motion read_motion(const Tab& t) {
  const std::string s = t.string("motion").value_or("free");
  if (s == "free") return Motion::Free;
  if (s == "fixed") return Motion::Fixed;
  if (s == "prescribed") return Motion::Prescribed;
  t.fail("motion", "must be \"free\", \"fixed\" or \"prescribed\" (got \"" + s + "\")");
}

std::vector<Vec2> read_shape(const Tab& t) {
  const int n = int(t.has("vertices")) + int(t.has("regular")) + int(t.has("box"));
  if (n == 0) t.fail_table("a grain needs one of vertices, regular or box");
  if (n > 1) t.fail_table("give only one of vertices, regular or box");
  std::vector<Vec2> v;
  if (t.has("vertices")) {
    const toml::node* node = t.get("vertices");
    if (!node->is_array()) t.fail("vertices", "expected an array of [x, y] points, got " + type_name(*node));
    for (const toml::node& e : *node->as_array()) {
      std::optional<Vec2> p = e.is_array() ? Tab::point(*e.as_array()) : std::nullopt;
      if (!p) t.fail("vertices", "every vertex must be an array of two finite numbers [x, y]");
      v.push_back(*p);
    }
  } else if (t.has("regular")) {
    const Tab r = *t.table("regular");
    r.allow({"sides", "radius", "center", "angle"});
    const std::int64_t sides = r.integer_at_least("sides", 6, 3);
    if (sides > 1000) r.fail("sides", "must be <= 1000");
    const double radius = r.positive("radius", 0.0005);
    const Vec2 c = r.vec2("center").value_or(Vec2{});
    const double a0 = r.number_or("angle", 0.0);
    for (std::int64_t k = 0; k < sides; ++k) {
      const double a = a0 + 2.0 * std::numbers::pi * double(k) / double(sides);
      v.push_back(c + Vec2{radius * std::cos(a), radius * std::sin(a)});
    }
  } else {
    const Tab b = *t.table("box");
    b.allow({"center", "width", "height", "angle"});
    if (!b.has("width")) b.fail_table("width is required");
    if (!b.has("height")) b.fail_table("height is required");
    const double w = b.positive("width", 0.0), h = b.positive("height", 0.0);
    const Vec2 c = b.vec2("center").value_or(Vec2{});
    const double a = b.number_or("angle", 0.0);
    const Vec2 corners[4] = {{-0.5 * w, -0.5 * h}, {0.5 * w, -0.5 * h}, {0.5 * w, 0.5 * h}, {-0.5 * w, 0.5 * h}};
    for (Vec2 q : corners) v.push_back(c + rotate(q, a));
  }
  const std::string why = polygon_invalid_reason(v);
  if (!why.empty()) {
    const char* k = t.has("vertices") ? "vertices" : t.has("regular") ? "regular" : "box";
    t.fail(k, "invalid polygon: " + why);
  }
  return v;
}

}  // namespace

int find_material(const Scene& scene, const std::string& name) {
  for (std::size_t i = 0; i < scene.materials.size(); ++i)
    if (scene.materials[i].name == name) return static_cast<int>(i);
  return -1;
}

Scene load_scene(const std::string& path, const SceneSchema& schema) {
  return load_scene_from_string(read_file(path, "scene file"), path, schema);
}

Scene load_scene_from_string(const std::string& text, const std::string& path, const SceneSchema& schema) {
  Scene sc;
  sc.path = path;
  sc.text = text;
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw InputError(path, std::max(1, static_cast<int>(e.source().begin.line)), "(syntax)", std::string(e.description()));
  }
  const Tab top(sc.path, root, "");
  {
    std::vector<std::string> allowed = {"description", "simulation", "material", "sample", "grain", "output"};
    allowed.insert(allowed.end(), schema.extra_tables.begin(), schema.extra_tables.end());
    top.allow(allowed);
  }
  top.string("description");

  // --- materials -------------------------------------------------------------------
  std::vector<MaterialInput> mats;
  {
    const std::vector<Tab> mt = table_array(top, "material");
    std::set<std::string> names;
    for (std::size_t i = 0; i < mt.size(); ++i) {
      mats.push_back(read_material(mt[i], i));
      if (!names.insert(mats.back().m.name).second) mt[i].fail("name", "duplicate material name \"" + mats.back().m.name + "\"");
    }
    if (mats.empty()) {
      MaterialInput d;
      d.tr_over_ts = 0.1;
      mats.push_back(d);
    }
  }
  auto material_index = [&](const Tab& t, std::string_view k) -> std::uint16_t {
    const std::optional<std::string> name = t.string(k);
    if (!name) return 0;
    for (std::size_t i = 0; i < mats.size(); ++i)
      if (mats[i].m.name == *name) return static_cast<std::uint16_t>(i);
    std::string list;
    for (const auto& m : mats) list += (list.empty() ? "" : ", ") + m.m.name;
    t.fail(k, "unknown material \"" + *name + "\" (defined: " + list + ")");
  };

  // --- simulation (read first; the sample's default seed is the scene seed) ----------
  const std::optional<Tab> sim = top.table("simulation");
  std::optional<double> dt_given, dt_factor_given, duration;
  std::optional<std::int64_t> steps, every_sim;
  if (sim) {
    sim->allow({"dt", "dt_factor", "duration", "steps", "output_every", "threads", "seed", "gravity", "contact_law",
                "max_overlap_fraction", "skin"});
    if (sim->has("dt") && sim->has("dt_factor")) sim->fail("dt_factor", "give either dt or dt_factor, not both");
    if (sim->has("dt")) dt_given = sim->positive("dt", 0.0);
    if (sim->has("dt_factor")) dt_factor_given = sim->positive("dt_factor", 0.05);
    if (sim->has("duration") && sim->has("steps")) sim->fail("steps", "give either duration or steps, not both");
    if (sim->has("duration")) duration = sim->positive("duration", 0.0);
    if (sim->has("steps")) {
      steps = sim->integer_at_least("steps", 1, 1);
      if (*steps > 1000000000000LL) sim->fail("steps", "must be <= 1e12");
    }
    if (sim->has("output_every")) every_sim = sim->integer_at_least("output_every", 1, 1);
    sc.threads = static_cast<int>(sim->integer_at_least("threads", 0, 0));
    if (sc.threads > 4096) sim->fail("threads", "must be <= 4096");
    sc.seed = static_cast<std::uint64_t>(sim->integer_at_least("seed", 1, 0));
    sc.settings.gravity = sim->vec2("gravity").value_or(Vec2{});
    sc.settings.contact_law = sim->string("contact_law").value_or("coulomb-spring");
    try {
      (void)make_contact_law(sc.settings.contact_law);
    } catch (const std::invalid_argument&) {
      sim->fail("contact_law", "unknown contact law \"" + sc.settings.contact_law + "\" (known: coulomb-spring)");
    }
    sc.settings.max_overlap_fraction = sim->positive("max_overlap_fraction", 0.25);
    if (sc.settings.max_overlap_fraction > 1.0) sim->fail("max_overlap_fraction", "must be <= 1");
    sc.skin = sim->non_negative("skin", 0.0);
  }
  if (!duration && !steps && !schema.run_length_required) steps = 1;
  if (!duration && !steps)
    throw InputError(sc.path, sim ? sim->line() : 1, "simulation", "one of duration [s] or steps is required");

  // --- sample ----------------------------------------------------------------------
  if (const std::optional<Tab> smp = top.table("sample")) {
    smp->allow({"file", "nx", "ny", "width", "height", "seed", "subcell", "shrink", "material", "origin"});
    const std::uint16_t mat = material_index(*smp, "material");
    sc.sample.material = mats[mat].m.name;
    const Vec2 origin = smp->vec2("origin").value_or(Vec2{});
    Sample s;
    if (smp->has("file")) {
      for (const char* k : {"nx", "ny", "width", "height", "seed", "subcell", "shrink"})
        if (smp->has(k)) smp->fail(k, "generator options cannot be combined with sample.file");
      std::filesystem::path f = *smp->string("file");
      if (f.empty()) smp->fail("file", "must not be empty");
      if (f.is_relative()) f = std::filesystem::path(sc.path).parent_path() / f;
      sc.sample.source = SampleSpec::Source::File;
      sc.sample.file = f.lexically_normal().string();
      s = read_sample(sc.sample.file);  // throws InputError naming the sample file
      sc.sample.generator = s.options;
    } else {
      VoronoiOptions& o = sc.sample.generator;
      o.nx = static_cast<int>(smp->integer_at_least("nx", 20, 1));
      o.ny = static_cast<int>(smp->integer_at_least("ny", 20, 1));
      if (o.nx > 100000) smp->fail("nx", "must be <= 100000");
      if (o.ny > 100000) smp->fail("ny", "must be <= 100000");
      if (std::int64_t(o.nx) * o.ny > 10000000) smp->fail("ny", "nx * ny must be <= 1e7 grains");
      o.width = smp->positive("width", 0.001 * o.nx);
      o.height = smp->positive("height", 0.001 * o.ny);
      o.seed = static_cast<std::uint64_t>(smp->integer_at_least("seed", static_cast<std::int64_t>(sc.seed), 0));
      o.subcell = smp->positive("subcell", 1.0);
      if (o.subcell > 1.0) smp->fail("subcell", "must be in (0, 1]");
      o.shrink = smp->positive("shrink", 1.0);
      if (o.shrink > 1.0) smp->fail("shrink", "must be in (0, 1]");
      sc.sample.source = SampleSpec::Source::Generated;
      try {
        s = generate_voronoi(o);
      } catch (const std::invalid_argument& e) {
        smp->fail_table(e.what());
      }
    }
    for (std::size_t k = 0; k < s.grains.size(); ++k) {
      GrainSpec g;
      g.vertices = s.grains[k];
      for (Vec2& p : g.vertices) p += origin;
      g.material = mat;
      g.origin = "sample[" + std::to_string(k) + "]";
      sc.grains.push_back(std::move(g));
    }
  }

  // --- explicit grains -------------------------------------------------------------
  for (const Tab& t : table_array(top, "grain")) {
    t.allow({"vertices", "regular", "box", "velocity", "spin", "motion", "material"});
    GrainSpec g;
    g.vertices = read_shape(t);
    g.motion = read_motion(t);
    g.velocity = t.vec2("velocity").value_or(Vec2{});
    g.spin = t.number_or("spin", 0.0);
    if (g.motion == Motion::Fixed && (t.has("velocity") || t.has("spin")) && (g.velocity != Vec2{} || g.spin != 0.0))
      t.fail(t.has("velocity") ? "velocity" : "spin", "a fixed grain cannot move (use motion = \"prescribed\")");
    g.material = material_index(t, "material");
    g.origin = t.prefix();
    sc.grains.push_back(std::move(g));
  }
  if (sc.grains.empty()) top.fail_table("the scene has no grains (add [sample] or [[grain]])");

  // --- time scales (model.md §5) ----------------------------------------------------
  double msum = 0.0, kn_max = 0.0;
  std::size_t nfree = 0;
  for (const GrainSpec& g : sc.grains)
    if (g.motion == Motion::Free) {
      msum += mats[g.material].m.density * polygon_area(g.vertices);
      ++nfree;
    }
  for (const MaterialInput& m : mats) kn_max = std::max(kn_max, m.m.contact.kn);
  sc.mean_free_mass = nfree ? msum / double(nfree) : 0.0;
  sc.t_s = nfree ? std::sqrt(sc.mean_free_mass / kn_max) : 0.0;

  // Damping from t_r / t_s: gamma_n = 1 / t_r = 1 / (ratio * t_s).
  for (MaterialInput& m : mats) {
    ContactParams& c = m.m.contact;
    if (m.tr_over_ts) c.gamma_n = sc.t_s > 0.0 ? 1.0 / (*m.tr_over_ts * sc.t_s) : 0.0;
    if (!m.gamma_t_given) c.gamma_t = m.gammat_over_gamman * c.gamma_n;
    // The derived parameters must be in World's range too (material_range_error): a ratio
    // near 0 or 1e308 overflows them to inf. The refusal names the key they came from.
    if (const MaterialRangeError e = material_range_error(m.m)) {
      const MaterialInput::Source s = e.key == "kt"        ? m.kt_from
                                      : e.key == "gamma_n" ? m.gamma_n_from
                                      : e.key == "gamma_t" ? m.gamma_t_from
                                                           : MaterialInput::Source{e.key, m.line};
      throw InputError(sc.path, s.line, m.prefix + "." + s.key,
                       s.key == e.key ? e.reason : "gives " + e.key + " out of range: " + e.reason);
    }
    sc.materials.push_back(m.m);
  }

  const double dt_default_factor = 0.05;
  if (dt_given) {
    sc.settings.dt = *dt_given;
    sc.dt_factor = sc.t_s > 0.0 ? sc.settings.dt / sc.t_s : 0.0;
  } else {
    if (sc.t_s <= 0.0)
      throw InputError(sc.path, sim ? sim->line("dt_factor") : 1, "simulation.dt_factor",
                       "no free grain, so t_s is undefined: give simulation.dt [s]");
    sc.dt_factor = dt_factor_given.value_or(dt_default_factor);
    sc.settings.dt = sc.dt_factor * sc.t_s;
    // A tiny dt_factor (5e-324) underflows to dt = 0 (found by fuzzing): refuse it here,
    // not with the World's std::invalid_argument.
    if (!(sc.settings.dt > 0.0) || !std::isfinite(sc.settings.dt))
      throw InputError(sc.path, sim ? sim->line("dt_factor") : 1, "simulation.dt_factor",
                       "dt = dt_factor * t_s = " + Tab::fmt(sc.settings.dt) + " s is not a positive finite time step");
  }
  if (duration) {
    const double n = *duration / sc.settings.dt;
    if (!(n <= 1e12)) sim->fail("duration", "more than 1e12 steps (duration / dt = " + Tab::fmt(n) + ")");
    const double r = std::round(n);
    sc.steps = static_cast<std::uint64_t>(std::abs(n - r) <= 1e-9 * std::max(1.0, n) ? r : std::ceil(n));
    sc.steps = std::max<std::uint64_t>(sc.steps, 1);
  } else {
    sc.steps = static_cast<std::uint64_t>(*steps);
  }
  sc.duration = double(sc.steps) * sc.settings.dt;

  // --- output ----------------------------------------------------------------------
  std::optional<std::int64_t> every_out;
  if (const std::optional<Tab> out = top.table("output")) {
    out->allow({"vtk", "contacts", "energy", "every"});
    sc.output.vtk = out->boolean("vtk").value_or(true);
    sc.output.contacts = out->boolean("contacts").value_or(true);
    sc.output.energy = out->boolean("energy").value_or(true);
    if (out->has("every")) {
      if (every_sim) out->fail("every", "also given as simulation.output_every: give one");
      every_out = out->integer_at_least("every", 1, 1);
    }
  }
  if (every_out) sc.output.every = static_cast<std::uint64_t>(*every_out);
  else if (every_sim) sc.output.every = static_cast<std::uint64_t>(*every_sim);
  else sc.output.every = std::max<std::uint64_t>(1, (sc.steps + 49) / 50);  // ~50 frames

  // --- the time step against the stability limit --------------------------------------
  const World w = build_world(sc);
  sc.dt_critical = w.critical_time_step();
  if (sc.settings.dt > sc.dt_critical) {
    const bool by_factor = !dt_given;
    const std::string k = by_factor ? "dt_factor" : "dt";
    const int line = sim ? sim->line(k) : 1;
    throw InputError(sc.path, line, "simulation." + k,
                     "time step " + Tab::fmt(sc.settings.dt) + " s exceeds the critical time step " +
                         Tab::fmt(sc.dt_critical) + " s (2/sqrt(2 k_n/m_min)); t_s = " + Tab::fmt(sc.t_s) +
                         " s, use dt_factor <= ~0.1");
  }
  return sc;
}

World build_world(const Scene& scene) {
  Grains g;
  std::size_t vertices = 0;
  for (const GrainSpec& s : scene.grains) vertices += s.vertices.size();
  g.reserve(scene.grains.size(), vertices);
  for (const GrainSpec& s : scene.grains)
    g.add(s.vertices, scene.materials.at(s.material).density, s.material, s.motion, s.velocity, s.spin,
          scene.settings.dt);
  WorldSettings settings = scene.settings;
  settings.skin = scene.skin;
  try {
    return World(std::move(g), scene.materials, settings);
  } catch (const SimulationError& e) {
    // The initial state is part of the input: an impossible one is bad input.
    std::string ids;
    for (std::uint32_t id : e.grains()) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    throw InputError(scene.path, 0, "grains", std::string("initial state: ") + e.what() + " (grains " + ids + ")");
  }
}

}  // namespace polydem
