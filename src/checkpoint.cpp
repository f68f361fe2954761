// Checkpoint file format and World (de)serialisation (checkpoint.hpp, docs/checkpoint.md).
#include "polydem/checkpoint.hpp"
#include "polydem/overlap.hpp"
#include "polydem/polygon.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "polydem/atomic_file.hpp"
#include "polydem/read_file.hpp"
#include "polydem/run_info.hpp"
#include "polydem/state_hash.hpp"
#include "polydem/world.hpp"

namespace polydem {

// Raw arrays are written as they lie in memory: these layouts are part of format 1.
static_assert(sizeof(Vec2) == 16 && std::is_trivially_copyable_v<Vec2>);
static_assert(sizeof(std::array<Vec2, gear::kOrder>) == 96);
static_assert(sizeof(std::array<double, gear::kOrder>) == 48);
// A new field in ContactHistory must be added to the "world" section (and the format
// version raised): this assertion fails to remind whoever adds it.
static_assert(sizeof(ContactHistory) == 3 * sizeof(double), "update serialize_world for the new ContactHistory fields");
static_assert(sizeof(Motion) == 1);

void BinReader::expect_end() const {
  if (remaining() != 0)
    throw InputError(file_, 0, section_, "trailing bytes: " + std::to_string(remaining()) + " bytes after the last field");
}

namespace {

constexpr std::size_t kMagicLen = 8;

std::uint64_t fnv1a(std::string_view s) {
  Fnv1a f;
  f.add(s.data(), s.size());
  return f.h;
}

template <class T>
void append(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

}  // namespace

std::string encode_checkpoint(const Checkpoint& c) {
  std::string out(kCheckpointMagic, kMagicLen);
  append(out, kCheckpointFormat);
  append(out, kEndianMarker);
  std::string version = version_string();  // the writer's, whatever c.program_version says
  if (version.size() > 0xffff) version.resize(0xffff);
  append(out, static_cast<std::uint16_t>(version.size()));
  out += version;
  append(out, static_cast<std::uint32_t>(c.sections.size()));
  for (const auto& [name, bytes] : c.sections) {
    if (name.empty() || name.size() > 0xffff) throw std::invalid_argument("checkpoint section name must have 1..65535 characters");
    append(out, static_cast<std::uint16_t>(name.size()));
    out += name;
    append(out, static_cast<std::uint64_t>(bytes.size()));
    out += bytes;
  }
  append(out, fnv1a(out));
  return out;
}

Checkpoint decode_checkpoint(std::string_view b, const std::string& file) {
  auto bad = [&](const std::string& key, const std::string& reason) { throw InputError(file, 0, key, reason); };
  if (b.empty()) bad("header", "truncated: empty file");
  if (b.size() < kMagicLen) {
    if (std::string_view(kCheckpointMagic, b.size()) == b) bad("header", "corrupted or truncated: file too short");
    bad("header", "not a polydem checkpoint (bad magic)");
  }
  if (b.substr(0, kMagicLen) != std::string_view(kCheckpointMagic, kMagicLen))
    bad("header", "not a polydem checkpoint (bad magic)");
  // Fixed header after the magic: version, endianness marker.
  if (b.size() < kMagicLen + 8) bad("header", "corrupted or truncated: header incomplete");
  std::uint32_t format = 0, marker = 0;
  std::memcpy(&format, b.data() + kMagicLen, 4);
  std::memcpy(&marker, b.data() + kMagicLen + 4, 4);
  if (format != kCheckpointFormat)
    bad("header", "unsupported format version: written by format " + std::to_string(format) +
                      ", this program reads " + std::to_string(kCheckpointFormat));
  if (marker != kEndianMarker)
    bad("header", "written on a machine with another byte order (endianness marker mismatch)");
  if (b.size() < kMagicLen + 8 + 2 + 4 + 8) bad("header", "corrupted or truncated: file too short");
  // The checksum covers everything before it: verified before any section is parsed.
  const std::string_view body = b.substr(0, b.size() - 8);
  std::uint64_t stored = 0;
  std::memcpy(&stored, b.data() + body.size(), 8);
  if (stored != fnv1a(body)) bad("checksum", "corrupted or truncated (checksum mismatch)");

  BinReader r(body.substr(kMagicLen + 8), file, "header");
  Checkpoint c;
  const auto vlen = r.get<std::uint16_t>("program_version");
  c.program_version = std::string(r.get_bytes(vlen, "program_version"));
  const auto count = r.get<std::uint32_t>("section_count");
  std::string previous;
  for (std::uint32_t s = 0; s < count; ++s) {
    const auto nlen = r.get<std::uint16_t>("section_name");
    if (nlen == 0) r.fail("section_name", "empty section name");
    std::string name(r.get_bytes(nlen, "section_name"));
    const auto len = r.get<std::uint64_t>("section_length");
    if (len > r.remaining())
      bad(name, "truncated section: " + std::to_string(len) + " bytes announced, " + std::to_string(r.remaining()) +
                    " left");
    if (s > 0 && !(previous < name)) bad(name, "duplicate or unsorted section name");
    std::string bytes(r.get_bytes(len, "section_bytes"));
    c.sections.emplace(name, std::move(bytes));
    previous = std::move(name);
  }
  if (r.remaining() != 0)
    bad("header", "trailing bytes: " + std::to_string(r.remaining()) + " bytes after the last section");
  return c;
}

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  write_file_atomic(path, encode_checkpoint(c), /*keep_previous=*/true);
}

Checkpoint read_checkpoint(const std::string& path) {
  return decode_checkpoint(read_file(path, "checkpoint"), path);
}

// ---------------------------------------------------------------------------------------
// World

std::string serialize_world(const World& w) {
  BinWriter o;
  const WorldSettings& st = w.settings();
  o.put(st.dt);
  o.put(st.gravity.x);
  o.put(st.gravity.y);
  o.put(st.max_overlap_fraction);
  o.put_string(st.contact_law);
  o.put<std::uint64_t>(st.parallel_min_grains);
  o.put(st.skin);

  o.put<std::uint64_t>(w.materials().size());
  for (const Material& m : w.materials()) {
    o.put_string(m.name);
    o.put(m.density);
    o.put(m.contact.kn);
    o.put(m.contact.kt);
    o.put(m.contact.mu);
    o.put(m.contact.gamma_n);
    o.put(m.contact.gamma_t);
  }

  const Grains& g = w.grains;
  o.put_vector(g.vert_offset);
  o.put_vector(g.body_vertices);
  o.put_vector(g.world_vertices);
  o.put_vector(g.area);
  o.put_vector(g.mass);
  o.put_vector(g.inertia);
  o.put_vector(g.radius);
  o.put_vector(g.material);
  o.put_vector(g.motion);
  o.put_vector(g.lin);
  o.put_vector(g.ang);

  const PairList& p = w.pairs;
  o.put_vector(p.keys());
  std::vector<double> hist(3 * p.history.size());
  for (std::size_t k = 0; k < p.history.size(); ++k) {
    hist[3 * k] = p.history[k].dx_t;
    hist[3 * k + 1] = p.history[k].fn_visc;
    hist[3 * k + 2] = p.history[k].ft_visc;
  }
  o.put_vector(hist);
  o.put_vector(p.active);

  o.put(w.broadphase.skin);
  o.put<std::uint64_t>(w.broadphase.rebuild_count());
  o.put_vector(w.broadphase.ref_position);
  o.put_vector(w.broadphase.ref_angle);

  const Energies& e = w.energies;
  for (double v : {e.kinetic_translational, e.kinetic_rotational, e.elastic_normal, e.elastic_tangential,
                   e.dissipated_damping, e.dissipated_friction, e.work_external})
    o.put(v);
  o.put(w.time);
  o.put<std::uint64_t>(w.step_count);
  return std::move(o.bytes);
}

namespace {

bool finite(Vec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

}  // namespace

World deserialize_world(std::string_view bytes, const std::string& file) {
  BinReader r(bytes, file, "world");
  auto bad = [&](const std::string& field, const std::string& reason) { r.fail(field, reason); };

  WorldSettings st;
  st.dt = r.get<double>("dt");
  st.gravity.x = r.get<double>("gravity");
  st.gravity.y = r.get<double>("gravity");
  st.max_overlap_fraction = r.get<double>("max_overlap_fraction");
  st.contact_law = r.get_string("contact_law");
  st.parallel_min_grains = static_cast<std::size_t>(r.get<std::uint64_t>("parallel_min_grains"));
  st.skin = r.get<double>("skin");
  if (!std::isfinite(st.skin) || st.skin < 0.0) bad("skin", "must be finite and >= 0");
  if (!(st.dt > 0.0) || !std::isfinite(st.dt)) bad("dt", "time step must be positive and finite");
  if (!finite(st.gravity)) bad("gravity", "not finite");
  if (!WorldSettings::overlap_fraction_in_range(st.max_overlap_fraction))
    bad("max_overlap_fraction", "must be in (0, 1] (the scene file's range)");

  const auto nmat = r.get<std::uint64_t>("materials");
  if (nmat == 0) bad("materials", "at least one material is needed");
  if (nmat > 0xffff || nmat > r.remaining() / 56) bad("materials", "truncated: too many materials announced");
  std::vector<Material> materials(static_cast<std::size_t>(nmat));
  for (Material& m : materials) {
    m.name = r.get_string("material.name");
    m.density = r.get<double>("material.density");
    m.contact.kn = r.get<double>("material.kn");
    m.contact.kt = r.get<double>("material.kt");
    m.contact.mu = r.get<double>("material.mu");
    m.contact.gamma_n = r.get<double>("material.gamma_n");
    m.contact.gamma_t = r.get<double>("material.gamma_t");
    // The scene file's ranges (material_range_error): a hand-edited checkpoint with, say,
    // a negative k_n would otherwise run until the step found it unphysical.
    if (const MaterialRangeError e = material_range_error(m))
      bad("material." + e.key, "material '" + m.name + "': " + e.reason);
  }

  Grains g;
  g.vert_offset = r.get_vector<std::uint32_t>("vert_offset");
  g.body_vertices = r.get_vector<Vec2>("body_vertices");
  g.world_vertices = r.get_vector<Vec2>("world_vertices");
  g.area = r.get_vector<double>("area");
  g.mass = r.get_vector<double>("mass");
  g.inertia = r.get_vector<double>("inertia");
  g.radius = r.get_vector<double>("radius");
  g.material = r.get_vector<std::uint16_t>("material");
  const auto motion = r.get_vector<std::uint8_t>("motion");
  g.lin = r.get_vector<std::array<Vec2, gear::kOrder>>("lin");
  g.ang = r.get_vector<std::array<double, gear::kOrder>>("ang");

  const std::size_t n = g.mass.size();
  auto same_size = [&](std::size_t size, const char* field) {
    if (size != n)
      bad(field, "inconsistent array sizes: " + std::to_string(size) + " entries for " + std::to_string(n) + " grains");
  };
  if (n > 0xffffffffull) bad("mass", "too many grains");
  if (g.vert_offset.size() != n + 1)
    bad("vert_offset", "inconsistent array sizes: " + std::to_string(g.vert_offset.size()) + " offsets for " +
                           std::to_string(n) + " grains (needs n + 1)");
  same_size(g.area.size(), "area");
  same_size(g.inertia.size(), "inertia");
  same_size(g.radius.size(), "radius");
  same_size(g.material.size(), "material");
  same_size(motion.size(), "motion");
  same_size(g.lin.size(), "lin");
  same_size(g.ang.size(), "ang");
  if (g.vert_offset[0] != 0) bad("vert_offset", "first offset must be 0");
  for (std::size_t i = 0; i < n; ++i)
    if (g.vert_offset[i + 1] < g.vert_offset[i] || g.vert_offset[i + 1] - g.vert_offset[i] < 3)
      bad("vert_offset", "grain " + std::to_string(i) + " has fewer than 3 vertices");
  if (g.vert_offset[n] != g.body_vertices.size())
    bad("body_vertices", "inconsistent array sizes: offsets end at " + std::to_string(g.vert_offset[n]) + ", " +
                             std::to_string(g.body_vertices.size()) + " vertices stored");
  if (g.world_vertices.size() != g.body_vertices.size())
    bad("world_vertices", "inconsistent array sizes: " + std::to_string(g.world_vertices.size()) + " world vertices, " +
                              std::to_string(g.body_vertices.size()) + " body vertices");
  for (const Vec2& v : g.body_vertices)
    if (!finite(v)) bad("body_vertices", "non-finite vertex");
  for (const Vec2& v : g.world_vertices)
    if (!finite(v)) bad("world_vertices", "non-finite vertex");
  g.motion.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::string id = "grain " + std::to_string(i);
    if (motion[i] > static_cast<std::uint8_t>(Motion::Prescribed)) bad("motion", id + ": unknown motion code");
    g.motion[i] = static_cast<Motion>(motion[i]);
    if (g.material[i] >= materials.size()) bad("material", id + " refers to an undefined material");
    if (!std::isfinite(g.area[i]) || !std::isfinite(g.radius[i]) || !(g.radius[i] >= 0.0))
      bad("radius", id + ": non-finite area or radius");
    // The Verlet check and the pairs proven apart bound a grain's rotation by its radius.
    if (g.radius[i] < (1.0 - 1e-9) * polygon_radius(g.body(i), Vec2{}))
      bad("radius", id + ": smaller than its largest centre-vertex distance");
    if (!(g.mass[i] > 0.0) || !std::isfinite(g.mass[i]) || !(g.inertia[i] > 0.0) || !std::isfinite(g.inertia[i]))
      bad("mass", id + ": mass and inertia must be positive and finite");
    for (int k = 0; k < gear::kOrder; ++k)
      if (!finite(g.lin[i][k]) || !std::isfinite(g.ang[i][k])) bad("lin", id + ": non-finite Gear derivative");
  }
  g.force.assign(n, Vec2{});
  g.torque.assign(n, 0.0);

  auto keys = r.get_vector<std::uint64_t>("pairs.key");
  const auto hist = r.get_vector<double>("pairs.history");
  auto active = r.get_vector<std::uint8_t>("pairs.active");
  if (hist.size() != 3 * keys.size() || active.size() != keys.size())
    bad("pairs", "inconsistent array sizes: " + std::to_string(keys.size()) + " keys, " + std::to_string(hist.size()) +
                     " history values, " + std::to_string(active.size()) + " active flags");
  std::vector<ContactHistory> history(keys.size());
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const std::uint64_t key = keys[k];
    if (k > 0 && !(keys[k - 1] < key)) bad("pairs.key", "keys not strictly ascending");
    if (!(PairList::first(key) < PairList::second(key)) || PairList::second(key) >= n)
      bad("pairs.key", "key " + std::to_string(key) + " does not name two grains i < j < n");
    if (active[k] > PairList::kSliding) bad("pairs.active", "flag other than 0, 1 or 2");
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(hist[3 * k + c])) bad("pairs.history", "non-finite contact history");
    history[k] = ContactHistory{hist[3 * k], hist[3 * k + 1], hist[3 * k + 2]};
  }
  PairList p;
  p.restore(std::move(keys), std::move(history), std::move(active));

  const double skin = r.get<double>("broadphase.skin");
  const auto rebuilds = r.get<std::uint64_t>("broadphase.rebuild_count");
  auto ref_position = r.get_vector<Vec2>("broadphase.ref_position");
  auto ref_angle = r.get_vector<double>("broadphase.ref_angle");
  if (!std::isfinite(skin) || skin < 0.0) bad("broadphase.skin", "must be finite and >= 0");
  if (ref_angle.size() != ref_position.size() || (ref_position.size() != 0 && ref_position.size() != n))
    bad("broadphase.ref_position", "inconsistent array sizes: " + std::to_string(ref_position.size()) +
                                       " positions, " + std::to_string(ref_angle.size()) + " angles for " +
                                       std::to_string(n) + " grains");
  for (std::size_t i = 0; i < ref_position.size(); ++i)
    if (!finite(ref_position[i]) || !std::isfinite(ref_angle[i])) bad("broadphase.ref_position", "non-finite value");

  Energies e;
  for (double* v : {&e.kinetic_translational, &e.kinetic_rotational, &e.elastic_normal, &e.elastic_tangential,
                    &e.dissipated_damping, &e.dissipated_friction, &e.work_external})
    *v = r.get<double>("energies");
  const double time = r.get<double>("time");
  const auto step_count = r.get<std::uint64_t>("step_count");
  r.expect_end();

  try {
    World w(std::move(g), std::move(materials), std::move(st), World::KeepState{});
    w.pairs = std::move(p);
    w.broadphase.skin = skin;
    w.broadphase.set_rebuild_count(rebuilds);
    w.broadphase.ref_position = std::move(ref_position);
    w.broadphase.ref_angle = std::move(ref_angle);
    w.energies = e;
    w.time = time;
    w.step_count = step_count;
    return w;
  } catch (const std::invalid_argument& ex) {
    throw InputError(file, 0, "world", ex.what());
  }
}

Checkpoint make_checkpoint(const World& w) {
  Checkpoint c;
  c.sections["world"] = serialize_world(w);
  BinWriter m;
  m.put<std::uint64_t>(w.step_count);
  m.put(w.time);
  m.put<std::uint64_t>(state_hash(w));
  c.sections["meta"] = std::move(m.bytes);
  // The overlap kernel's hints (PairList::hint): a section of their own, so that the
  // "world" section keeps its layout and a checkpoint written before them still reads
  // (its pairs start without hints).
  BinWriter h;
  h.put_vector(w.pairs.hint);
  c.sections["pair_hints"] = std::move(h.bytes);
  return c;
}

World restore_world(const Checkpoint& c, const std::string& file) {
  const auto ws = c.sections.find("world");
  if (ws == c.sections.end()) throw InputError(file, 0, "world", "missing section");
  World w = deserialize_world(ws->second, file);
  const auto ms = c.sections.find("meta");
  if (ms == c.sections.end()) throw InputError(file, 0, "meta", "missing section");
  BinReader m(ms->second, file, "meta");
  const auto step = m.get<std::uint64_t>("step_count");
  (void)m.get<double>("time");
  const auto hash = m.get<std::uint64_t>("state_hash");
  m.expect_end();
  if (step != w.step_count || hash != state_hash(w))
    throw InputError(file, 0, "meta", "the restored world does not match the recorded state hash " + hash_hex(hash));
  if (const auto hs = c.sections.find("pair_hints"); hs != c.sections.end()) {
    BinReader h(hs->second, file, "pair_hints");
    auto hints = h.get_vector<std::uint16_t>("hint");
    h.expect_end();
    if (hints.size() != w.pairs.size())
      throw InputError(file, 0, "pair_hints.hint",
                       std::to_string(hints.size()) + " hints for " + std::to_string(w.pairs.size()) + " pairs");
    for (std::size_t k = 0; k < hints.size(); ++k)
      if (hints[k] != 0 && (hints[k] & ~std::uint16_t{0x0fff}) != kOverlapHintValid)
        throw InputError(file, 0, "pair_hints.hint",
                         "pair " + std::to_string(k) + ": " + std::to_string(hints[k]) +
                             " is neither 0 nor a hint (0x8000 | 12 bits of crossings)");
    w.pairs.hint = std::move(hints);
  }
  return w;
}

}  // namespace polydem
