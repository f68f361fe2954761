#include "polydem/specimen_checkpoint.hpp"

#include <cmath>

#include <fmt/format.h>

namespace polydem {

namespace {

void put_strain(BinWriter& o, const Strain2& e) {
  o.put(e.xx);
  o.put(e.xy);
  o.put(e.yy);
  o.put(e.rotation);
}

Strain2 get_strain(BinReader& r, const char* field) {
  Strain2 e;
  e.xx = r.get<double>(field);
  e.xy = r.get<double>(field);
  e.yy = r.get<double>(field);
  e.rotation = r.get<double>(field);
  return e;
}

void check_vertices(BinReader& r, const World& w, const std::vector<MembraneVertex>& v, const char* field) {
  for (const MembraneVertex& mv : v)
    if (mv.grain >= w.grains.size() || mv.vertex >= w.grains.vert_offset[mv.grain + 1] - w.grains.vert_offset[mv.grain])
      r.fail(field, "membrane vertex does not name a grain vertex");
}

}  // namespace

Checkpoint make_specimen_checkpoint(const Specimen& s, const PathState* path) {
  Checkpoint c = make_checkpoint(s.world);
  BinWriter m;
  m.put(s.membrane->sigma1);
  m.put(s.membrane->sigma3);
  m.put<std::uint64_t>(s.membrane->built_at_step());
  m.put<std::uint64_t>(s.membrane->checked_at_step());
  m.put_vector(s.membrane->membrane().vertices);
  c.sections["membrane"] = std::move(m.bytes);

  BinWriter g;
  g.put_vector(s.gauge.reference_vertices());
  g.put_vector(s.gauge.reference_positions());
  put_strain(g, s.gauge.accumulated());
  c.sections["gauge"] = std::move(g.bytes);

  if (path) {
    BinWriter p;
    p.put<std::uint64_t>(path->segment);
    p.put<std::uint8_t>(static_cast<std::uint8_t>(path->phase));
    p.put(path->phase_start);
    p.put(path->start.sigma1);
    p.put(path->start.sigma3);
    p.put(path->next_check);
    p.put<std::int64_t>(path->calm_checks);
    put_strain(p, path->last_strain);
    put_strain(p, path->hold_strain);
    c.sections["path"] = std::move(p.bytes);
  }
  return c;
}

std::unique_ptr<Specimen> restore_specimen(const Checkpoint& c, const ExperimentConfig& cfg, const std::string& file,
                                           std::optional<PathState>* path_out) {
  auto s = std::unique_ptr<Specimen>(new Specimen{restore_world(c, file), nullptr, {}});
  auto section = [&](const char* name) -> const std::string& {
    const auto it = c.sections.find(name);
    if (it == c.sections.end()) throw InputError(file, 0, name, "missing section (not a specimen checkpoint?)");
    return it->second;
  };
  auto load = std::make_unique<MembraneLoad>(cfg.membrane);
  {
    BinReader r(section("membrane"), file, "membrane");
    load->sigma1 = r.get<double>("sigma1");
    load->sigma3 = r.get<double>("sigma3");
    const auto built = r.get<std::uint64_t>("built_at");
    const auto checked = r.get<std::uint64_t>("checked_at");
    Membrane m;
    m.vertices = r.get_vector<MembraneVertex>("vertices");
    r.expect_end();
    if (!std::isfinite(load->sigma1) || !std::isfinite(load->sigma3)) r.fail("sigma1", "not finite");
    if (m.vertices.size() < 3) r.fail("vertices", "a membrane needs at least 3 vertices");
    check_vertices(r, s->world, m.vertices, "vertices");
    load->restore(std::move(m), built, checked);
  }
  {
    BinReader r(section("gauge"), file, "gauge");
    auto verts = r.get_vector<MembraneVertex>("vertices");
    auto ref = r.get_vector<Vec2>("reference");
    const Strain2 acc = get_strain(r, "accumulated");
    r.expect_end();
    if (ref.size() != verts.size()) r.fail("reference", "one position per vertex expected");
    check_vertices(r, s->world, verts, "vertices");
    s->gauge.restore(std::move(verts), std::move(ref), acc);
  }
  if (path_out) {
    path_out->reset();
    const auto it = c.sections.find("path");
    if (it != c.sections.end()) {
      BinReader r(it->second, file, "path");
      PathState p;
      p.segment = r.get<std::uint64_t>("segment");
      const auto phase = r.get<std::uint8_t>("phase");
      if (phase > 1) r.fail("phase", "unknown phase");
      p.phase = static_cast<Phase>(phase);
      p.phase_start = r.get<double>("phase_start");
      p.start.sigma1 = r.get<double>("start");
      p.start.sigma3 = r.get<double>("start");
      p.next_check = r.get<double>("next_check");
      p.calm_checks = static_cast<int>(r.get<std::int64_t>("calm_checks"));
      p.last_strain = get_strain(r, "last_strain");
      p.hold_strain = get_strain(r, "hold_strain");
      r.expect_end();
      *path_out = p;
    }
  }
  s->membrane = load.get();
  s->world.loads.push_back(std::move(load));
  return s;
}

std::unique_ptr<Specimen> clone_specimen(const Specimen& s, const ExperimentConfig& cfg) {
  const Checkpoint c = decode_checkpoint(encode_checkpoint(make_specimen_checkpoint(s)), "(in-memory copy)");
  return restore_specimen(c, cfg, "(in-memory copy)");
}

void check_specimen_physics(const Specimen& s, const ExperimentConfig& cfg, const std::string& file) {
  const std::vector<Material>& have = s.world.materials();
  const std::vector<Material>& want = cfg.scene.materials;
  const std::string why =
      " (the specimen was made with other parameters than this experiment's: its own would be "
      "used while the outputs report the experiment's)";
  if (have.size() != want.size())
    throw InputError(file, 0, "world.materials",
                     fmt::format("{} material(s), the experiment has {}{}", have.size(), want.size(), why));
  // The values the file gives (density, k_n, k_t, mu, gravity) must be equal. Those that
  // follow from the sample's mean grain mass through t_s (dt, gamma_n, gamma_t) may differ
  // by round-off: a sweep's samples, one experiment file with seeds seed + k, have the
  // same area but their masses summed in another order (sweep.cpp lets these three vary
  // between samples too); 1e-9 of the value is far above that and far below a change
  // anyone would make.
  const auto differ = [&](const std::string& key, double a, double b, double rel) {
    if (!(std::fabs(a - b) <= rel * std::fabs(b)))
      throw InputError(file, 0, key, fmt::format("{:.17g} in the specimen, {:.17g} in the experiment{}", a, b, why));
  };
  constexpr double kExact = 0.0, kRoundOff = 1e-9;
  for (std::size_t i = 0; i < have.size(); ++i) {
    const std::string k = "material[" + std::to_string(i) + "].";
    differ(k + "density", have[i].density, want[i].density, kExact);
    differ(k + "kn", have[i].contact.kn, want[i].contact.kn, kExact);
    differ(k + "kt", have[i].contact.kt, want[i].contact.kt, kExact);
    differ(k + "mu", have[i].contact.mu, want[i].contact.mu, kExact);
    differ(k + "gamma_n", have[i].contact.gamma_n, want[i].contact.gamma_n, kRoundOff);
    differ(k + "gamma_t", have[i].contact.gamma_t, want[i].contact.gamma_t, kRoundOff);
  }
  const WorldSettings& a = s.world.settings();
  const WorldSettings& b = cfg.scene.settings;
  differ("settings.dt", a.dt, b.dt, kRoundOff);
  differ("settings.gravity.x", a.gravity.x, b.gravity.x, kExact);
  differ("settings.gravity.y", a.gravity.y, b.gravity.y, kExact);
  if (a.contact_law != b.contact_law)
    throw InputError(file, 0, "settings.contact_law",
                     "'" + a.contact_law + "' in the specimen, '" + b.contact_law + "' in the experiment" + why);
}

}  // namespace polydem
