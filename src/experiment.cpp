// Experiment files: a scene plus the loading tables (docs/experiments.md).
#include "polydem/experiment.hpp"
#include "polydem/run_control.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "polydem/atomic_file.hpp"
#include "polydem/input_error.hpp"
#include "polydem/read_file.hpp"
#include "polydem/runner.hpp"
#include "polydem/vtk_writer.hpp"
#include "toml_table.hpp"

namespace polydem {

namespace {

using detail::Tab;

const std::vector<std::string> kExperimentTables = {"membrane", "loading", "preparation", "biaxial", "probes",
                                                    "sweep", "reload", "path"};

// [path] pq / sigma / pq_over_p0 / sigma_over_p0: an array of [a, b] pairs.
// Each point's pressure p = (sigma1 + sigma3) / 2 is bounded as p0 and the sweep's
// pressures are (<= 0.05 k_n; sigma3 >= 0 then keeps sigma1 <= 0.1 k_n, as q < p does in
// the sweep): above that the overlaps exceed a few % of a grain and the run would stop as
// unphysical (exit 3) after its preparation instead of being refused here.
std::vector<StressPoint> read_path_points(const Tab& t, double p0, double kn) {
  const char* keys[] = {"pq", "sigma", "pq_over_p0", "sigma_over_p0"};
  int found = 0;
  std::vector<StressPoint> out;
  for (int k = 0; k < 4; ++k) {
    const toml::node* n = t.get(keys[k]);
    if (!n) continue;
    if (++found > 1) t.fail(keys[k], "give one of pq, sigma, pq_over_p0, sigma_over_p0");
    if (!n->is_array()) t.fail(keys[k], "expected an array of [a, b] pairs");
    const toml::array& a = *n->as_array();
    if (a.empty()) t.fail(keys[k], "needs at least one point");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::optional<Vec2> v = a[i].is_array() ? Tab::point(*a[i].as_array()) : std::nullopt;
      const std::string key = std::string(keys[k]) + "[" + std::to_string(i) + "]";
      if (!v) t.fail(keys[k], key + ": expected [a, b] with two finite numbers");
      const double scale = (k >= 2) ? p0 : 1.0;
      // value_or: v is set here (fail does not return), but GCC 12 warns otherwise.
      const Vec2 pt = v.value_or(Vec2{});
      const StressPoint sp = (k % 2 == 0) ? StressPoint::from_pq(pt.x * scale, pt.y * scale)
                                          : StressPoint{pt.x * scale, pt.y * scale};
      if (!(sp.sigma1 >= 0.0) || !(sp.sigma3 >= 0.0))
        t.fail(keys[k], key + ": sigma1 and sigma3 must be >= 0 (a membrane cannot pull)");
      if (!(sp.p() <= 0.05 * kn))
        t.fail(keys[k], key + ": p = (sigma1 + sigma3) / 2 must be <= 0.05 k_n (got sigma1 = " + Tab::fmt(sp.sigma1) +
                            ", sigma3 = " + Tab::fmt(sp.sigma3) + "; overlaps would exceed a few % of a grain)");
      out.push_back(sp);
    }
  }
  if (!found) t.fail_table("one of pq, sigma, pq_over_p0, sigma_over_p0 is required");
  return out;
}

std::string num(double v) { return fmt::format("{:.17g}", v); }

}  // namespace

ExperimentConfig load_experiment(const std::string& path) {
  return load_experiment_from_string(read_file(path, "experiment file"), path);
}

ExperimentConfig load_experiment_from_string(const std::string& text, const std::string& path) {
  ExperimentConfig c;
  SceneSchema schema;
  schema.extra_tables = kExperimentTables;
  schema.run_length_required = false;
  c.scene = load_scene_from_string(text, path, schema);  // validates the scene part
  const toml::table root = toml::parse(text, path);         // parses: load_scene succeeded
  const Tab top(c.scene.path, root, "");
  const double ts = c.scene.t_s;
  double kn = 0.0;
  for (const Material& m : c.scene.materials) kn = std::max(kn, m.contact.kn);

  if (auto t = top.table("membrane")) {
    t->allow({"theta_th", "theta_th_deg", "rebuild_every", "gamma_b"});
    if (t->has("theta_th") && t->has("theta_th_deg")) t->fail("theta_th_deg", "give theta_th or theta_th_deg, not both");
    if (t->has("theta_th")) c.membrane.theta_th = t->non_negative("theta_th", c.membrane.theta_th);
    if (t->has("theta_th_deg")) c.membrane.theta_th = t->non_negative("theta_th_deg", 45.0) * std::numbers::pi / 180.0;
    if (!(c.membrane.theta_th < std::numbers::pi))
      t->fail(t->has("theta_th") ? "theta_th" : "theta_th_deg", "must be below pi (180 degrees)");
    c.membrane.rebuild_every = static_cast<std::uint64_t>(t->integer_at_least("rebuild_every", 100, 1));
    if (t->has("gamma_b")) c.membrane.gamma_b = t->non_negative("gamma_b", 0.0);
  }

  double check_ts = 5.0, min_hold_ts = 20.0, max_hold_ts = 5000.0;
  if (auto t = top.table("loading")) {
    t->allow({"t0_over_ts", "check_every_ts", "min_hold_ts", "max_hold_ts", "force_tol", "strain_rel_tol",
              "fail_strain", "record_every"});
    c.t0_over_ts = t->positive("t0_over_ts", c.t0_over_ts);
    check_ts = t->positive("check_every_ts", check_ts);
    min_hold_ts = t->non_negative("min_hold_ts", min_hold_ts);
    max_hold_ts = t->positive("max_hold_ts", max_hold_ts);
    c.path.force_tol = t->positive("force_tol", c.path.force_tol);
    c.path.strain_rel_tol = t->positive("strain_rel_tol", c.path.strain_rel_tol);
    c.path.fail_strain = t->positive("fail_strain", c.path.fail_strain);
    c.path.record_every = static_cast<std::uint64_t>(t->integer_at_least("record_every", 0, 0));
  }
  c.t0 = c.t0_over_ts * ts;
  c.path.ramp_time = c.t0;
  c.path.check_every = check_ts * ts;
  c.path.min_hold = min_hold_ts * ts;
  c.path.max_hold = max_hold_ts * ts;
  c.path.kn = kn;
  // t0 / dt steps per ramp, bounded like a scene's steps; a tiny dt_factor made the
  // default record_every below overflow the integer conversion (found by fuzzing).
  if (const double ramp_steps = c.t0 / c.scene.settings.dt; !(ramp_steps <= 1e12)) {
    const std::string why = "the ramp t0 = t0_over_ts * t_s is more than 1e12 time steps (t0 / dt = " +
                            Tab::fmt(ramp_steps) + ")";
    if (auto t = top.table("loading"); t && t->has("t0_over_ts")) t->fail("t0_over_ts", why);
    if (auto t = top.table("simulation"); t && t->has("dt_factor")) t->fail("dt_factor", why);
    if (auto t = top.table("simulation"); t && t->has("dt")) t->fail("dt", why);
    throw InputError(c.scene.path, 1, "loading.t0_over_ts", why);
  }
  if (c.path.record_every == 0)
    c.path.record_every = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(c.t0 / c.scene.settings.dt / 50.0));

  c.p0 = 1e-3 * kn;
  if (auto t = top.table("preparation")) {
    t->allow({"p0", "p0_over_kn"});
    if (t->has("p0") && t->has("p0_over_kn")) t->fail("p0_over_kn", "give p0 or p0_over_kn, not both");
    if (t->has("p0")) c.p0 = t->positive("p0", c.p0);
    if (t->has("p0_over_kn")) c.p0 = t->positive("p0_over_kn", 1e-3) * kn;
    if (c.p0 > 0.05 * kn) t->fail(t->has("p0") ? "p0" : "p0_over_kn", "must be <= 0.05 k_n (overlaps would exceed a few % of a grain)");
  }
  if (auto t = top.table("biaxial")) {
    t->allow({"mode", "dq_over_p", "max_q_over_p"});
    const std::string mode = t->string("mode").value_or("constant_p");
    if (mode != "constant_p" && mode != "constant_sigma3") t->fail("mode", "must be \"constant_p\" or \"constant_sigma3\"");
    c.biaxial.constant_p = mode == "constant_p";
    c.biaxial.dq_over_p = t->positive("dq_over_p", c.biaxial.dq_over_p);
    c.biaxial.max_q_over_p = t->positive("max_q_over_p", c.biaxial.max_q_over_p);
    if (c.biaxial.constant_p && c.biaxial.max_q_over_p >= 1.0)
      t->fail("max_q_over_p", "must be < 1 at constant p (sigma3 = p - q must stay positive)");
  } else {
    c.biaxial.max_q_over_p = 0.95;
  }
  if (auto t = top.table("path")) {
    t->allow({"pq", "sigma", "pq_over_p0", "sigma_over_p0", "from_zero"});
    c.path_spec.points = read_path_points(*t, c.p0, kn);
    c.path_spec.from_zero = t->boolean("from_zero").value_or(false);
  }
  if (auto t = top.table("probes")) {
    t->allow({"directions", "amplitude_over_p", "q_over_p", "relax_over_t0", "drift_correction"});
    c.probes.relax_over_t0 = t->non_negative("relax_over_t0", c.probes.relax_over_t0);
    // With t0 <= 1e12 steps (above) this keeps the probe's step counts far inside 64 bits.
    if (c.probes.relax_over_t0 > 1e3) t->fail("relax_over_t0", "must be <= 1000 (relaxations of at most 1000 ramps)");
    c.probes.drift_correction = t->boolean("drift_correction").value_or(c.probes.drift_correction);
    c.probes.directions = static_cast<int>(t->integer_at_least("directions", c.probes.directions, 3));
    if (c.probes.directions > 3600) t->fail("directions", "must be <= 3600");
    c.probes.amplitude_over_p = t->positive("amplitude_over_p", c.probes.amplitude_over_p);
    if (c.probes.amplitude_over_p > 0.1) t->fail("amplitude_over_p", "must be <= 0.1 (probes are small increments)");
    c.probes.q_over_p = t->non_negative("q_over_p", c.probes.q_over_p);
    if (c.probes.q_over_p >= 1.0) t->fail("q_over_p", "must be < 1");
  }
  if (auto t = top.table("sweep")) {
    t->allow({"p_over_p0", "q_over_p", "samples", "directions"});
    auto list = [&](std::string_view k, std::vector<double> def, double lo, bool lo_open, double hi) {
      const toml::node* n = t->get(k);
      if (!n) return def;
      if (!n->is_array()) t->fail(k, "expected an array of numbers, got " + detail::type_name(*n));
      const toml::array& a = *n->as_array();
      if (a.empty()) t->fail(k, "must not be empty");
      if (a.size() > 1000) t->fail(k, "at most 1000 values");
      std::vector<double> v;
      for (std::size_t i = 0; i < a.size(); ++i) {
        double x;
        if (a[i].is_integer()) x = static_cast<double>(a[i].as_integer()->get());
        else if (a[i].is_floating_point()) x = a[i].as_floating_point()->get();
        else t->fail(k, "element " + std::to_string(i) + ": expected a number, got " + detail::type_name(a[i]));
        if (!std::isfinite(x) || (lo_open ? !(x > lo) : !(x >= lo)) || !(x < hi))
          t->fail(k, fmt::format("element {} = {} must be in {}{}, {})", i, x, lo_open ? "(" : "[", lo, hi));
        if (!v.empty() && !(x > v.back())) t->fail(k, fmt::format("must be strictly increasing (element {} = {})", i, x));
        v.push_back(x);
      }
      return v;
    };
    c.sweep.p_over_p0 = list("p_over_p0", c.sweep.p_over_p0, 0.0, true, 50.0);
    if (c.p0 * c.sweep.p_over_p0.back() > 0.05 * kn) t->fail("p_over_p0", "p must be <= 0.05 k_n");
    c.sweep.q_over_p = list("q_over_p", c.sweep.q_over_p, 0.0, false, 1.0);
    c.sweep.samples = static_cast<int>(t->integer_at_least("samples", c.sweep.samples, 1));
    if (c.sweep.samples > 10000) t->fail("samples", "must be <= 10000");
    if (t->has("directions")) {
      c.sweep.directions = static_cast<int>(t->integer_at_least("directions", 3, 3));
      if (c.sweep.directions > 3600) t->fail("directions", "must be <= 3600");
    }
  }
  if (auto t = top.table("reload")) {
    t->allow({"q_over_p", "unload_over_p", "directions", "amplitude_over_p", "ramp_over_t0", "samples",
              "drift_correction", "detect_from_over_p"});
    ReloadSpec& r = c.reload;
    r.q_over_p = t->positive("q_over_p", r.q_over_p);
    if (r.q_over_p >= 1.0) t->fail("q_over_p", "must be < 1 (q1 = q_over_p p0)");
    r.unload_over_p = t->positive("unload_over_p", r.unload_over_p);
    if (r.unload_over_p >= r.q_over_p) t->fail("unload_over_p", "must be < q_over_p (unloading must keep q > 0)");
    r.directions = static_cast<int>(t->integer_at_least("directions", r.directions, 1));
    if (r.directions > 360) t->fail("directions", "must be <= 360");
    r.amplitude_over_p = t->positive("amplitude_over_p", r.amplitude_over_p);
    if (r.amplitude_over_p >= 1.0 - r.q_over_p)
      t->fail("amplitude_over_p", "must be < 1 - q_over_p (sigma3 = p - q must stay positive along every reload)");
    r.ramp_over_t0 = t->positive("ramp_over_t0", r.ramp_over_t0);
    // With t0 <= 1e12 steps (above) this keeps the reload's step counts far inside 64 bits.
    if (r.ramp_over_t0 > 1e3) t->fail("ramp_over_t0", "must be <= 1000 (reloads of at most 1000 ramps)");
    r.samples = static_cast<int>(t->integer_at_least("samples", r.samples, 8));
    if (r.samples > 100000) t->fail("samples", "must be <= 100000");
    r.drift_correction = t->boolean("drift_correction").value_or(r.drift_correction);
    r.detect_from_over_p = t->non_negative("detect_from_over_p", r.detect_from_over_p);
    if (r.detect_from_over_p >= r.amplitude_over_p)
      t->fail("detect_from_over_p", "must be < amplitude_over_p (the detector needs samples)");
  }
  return c;
}

std::vector<std::pair<std::string, std::string>> ExperimentConfig::parameters() const {
  std::vector<std::pair<std::string, std::string>> p;
  // The scene part as every run records it (runner.cpp), less what an experiment does not
  // use (its run length comes from the loading path) or what depends on how the file was
  // named on the command line.
  for (auto& kv : scene_run_info(scene, "").parameters)
    if (kv.first != "scene" && kv.first != "simulation.steps" && kv.first != "simulation.duration" &&
        kv.first != "output.every")
      p.push_back(std::move(kv));
  for (std::size_t i = 0; i < scene.materials.size(); ++i) {
    const ContactParams& m = scene.materials[i].contact;
    p.emplace_back("material[" + std::to_string(i) + "].tr_over_ts",
                   num(m.gamma_n > 0 ? 1.0 / (m.gamma_n * scene.t_s) : INFINITY));
  }
  p.emplace_back("grains", std::to_string(scene.grains.size()));
  p.emplace_back("membrane.theta_th", num(membrane.theta_th));
  p.emplace_back("membrane.rebuild_every", std::to_string(membrane.rebuild_every));
  p.emplace_back("membrane.gamma_b", membrane.gamma_b < 0 ? "gamma_t" : num(membrane.gamma_b));
  p.emplace_back("loading.t0_over_ts", num(t0_over_ts));
  p.emplace_back("loading.t0", num(t0));
  p.emplace_back("loading.check_every", num(path.check_every));
  p.emplace_back("loading.min_hold", num(path.min_hold));
  p.emplace_back("loading.max_hold", num(path.max_hold));
  p.emplace_back("loading.force_tol", num(path.force_tol));
  p.emplace_back("loading.strain_rel_tol", num(path.strain_rel_tol));
  p.emplace_back("loading.fail_strain", num(path.fail_strain));
  p.emplace_back("preparation.p0", num(p0));
  p.emplace_back("biaxial.mode", biaxial.constant_p ? "constant_p" : "constant_sigma3");
  p.emplace_back("biaxial.dq_over_p", num(biaxial.dq_over_p));
  p.emplace_back("biaxial.max_q_over_p", num(biaxial.max_q_over_p));
  if (!path_spec.points.empty()) {
    std::string pts;
    for (const StressPoint& q : path_spec.points) pts += (pts.empty() ? "" : "; ") + num(q.sigma1) + " " + num(q.sigma3);
    p.emplace_back("path.sigma1_sigma3", pts);
    p.emplace_back("path.from_zero", path_spec.from_zero ? "true" : "false");
  }
  p.emplace_back("probes.directions", std::to_string(probes.directions));
  p.emplace_back("probes.amplitude_over_p", num(probes.amplitude_over_p));
  p.emplace_back("probes.q_over_p", num(probes.q_over_p));
  p.emplace_back("probes.relax_over_t0", num(probes.relax_over_t0));
  p.emplace_back("probes.drift_correction", probes.drift_correction ? "true" : "false");
  p.emplace_back("reload.q_over_p", num(reload.q_over_p));
  p.emplace_back("reload.unload_over_p", num(reload.unload_over_p));
  p.emplace_back("reload.directions", std::to_string(reload.directions));
  p.emplace_back("reload.amplitude_over_p", num(reload.amplitude_over_p));
  p.emplace_back("reload.ramp_over_t0", num(reload.ramp_over_t0));
  p.emplace_back("reload.samples", std::to_string(reload.samples));
  p.emplace_back("reload.drift_correction", reload.drift_correction ? "true" : "false");
  p.emplace_back("reload.detect_from_over_p", num(reload.detect_from_over_p));
  return p;
}

RunInfo experiment_run_info(const ExperimentConfig& cfg, const std::string& command) {
  RunInfo r;
  r.command = command;
  r.seed = cfg.scene.sample.source == SampleSpec::Source::Generated ? cfg.scene.sample.generator.seed : cfg.scene.seed;
  r.parameters = cfg.parameters();
  return r;
}

std::unique_ptr<Specimen> make_specimen(const ExperimentConfig& cfg) {
  auto s = std::unique_ptr<Specimen>(new Specimen{build_world(cfg.scene), nullptr, {}});
  auto load = std::make_unique<MembraneLoad>(cfg.membrane);
  load->rebuild(s->world);
  s->membrane = load.get();
  s->world.loads.push_back(std::move(load));
  s->gauge.reset(s->world, s->membrane->membrane());
  return s;
}

StressPath::Event run_path(Specimen& s, const ExperimentConfig& cfg, const std::vector<StressPoint>& targets,
                           const StressPath::Recorder& recorder, std::vector<SegmentResult>* results) {
  StressPath path(s.world, *s.membrane, s.gauge, targets, cfg.path);
  path.recorder = recorder;
  StressPath::Event e;
  do {
    throw_if_stop_requested();  // a stop abandons the preparation (run_control.hpp)
    e = path.step();
  } while (e != StressPath::Event::Failed && e != StressPath::Event::Finished);
  if (results) *results = path.results();
  return e;
}

struct SpecimenSnapshots::Impl {
  VtkOutput vtk;
  Impl(const std::string& dir, const RunInfo& info) : vtk(dir, "specimen", info) {}
};

SpecimenSnapshots::SpecimenSnapshots(const std::string& dir, const RunInfo& info)
    : impl_(std::make_unique<Impl>(dir, info)) {
  std::filesystem::create_directories(dir);
}

SpecimenSnapshots::~SpecimenSnapshots() = default;

void SpecimenSnapshots::write(const Specimen& s) {
  World& w = const_cast<World&>(s.world);  // records only: the dynamic state is not touched
  w.records = w.contact_snapshot();
  impl_->vtk.write(w, true);
  const std::vector<Vec2> pos = s.membrane->positions(w);
  // Normal traction of each segment: sigma_nn for its outward normal (Eq. 4).
  std::vector<double> tn(pos.size());
  for (std::size_t k = 0; k < pos.size(); ++k) {
    const Vec2 t = pos[(k + 1) % pos.size()] - pos[k];
    const double l2 = norm2(t);
    tn[k] = l2 > 0.0 ? (s.membrane->sigma3 * t.y * t.y + s.membrane->sigma1 * t.x * t.x) / l2 : 0.0;
  }
  impl_->vtk.write_membrane(pos, tn, "normal_traction", w.time, w.step_count);
}

struct MeasuresLog::Impl {
  AppendingFile file;
  explicit Impl(const std::string& p) : file(p) {}
};

MeasuresLog::MeasuresLog(const std::string& path, const RunInfo& info) : impl_(std::make_unique<Impl>(path)) {
  impl_->file.write(as_comment_header(info));
  impl_->file.write(
      "step,time,segment,phase,sigma1,sigma3,p,q,area,boundary_xx,boundary_yy,boundary_xy,internal_xx,internal_yy,"
      "internal_xy,eps_xx,eps_yy,eps_xy,eps_v,eps_gamma,kinetic,elastic,unbalanced,contacts,sliding\n");
}

MeasuresLog::~MeasuresLog() = default;

void MeasuresLog::append(const Measures& m, const World& w, std::uint64_t segment, Phase phase) {
  impl_->file.write(fmt::format(
      "{},{:.17g},{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},"
      "{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{}\n",
      w.step_count, w.time, segment, phase == Phase::Ramp ? "ramp" : "hold", m.sigma1, m.sigma3, m.p, m.q, m.area,
      m.boundary.xx, m.boundary.yy, m.boundary.xy, m.internal.xx, m.internal.yy, m.internal.xy, m.strain.xx,
      m.strain.yy, m.strain.xy, m.eps.volumetric, m.eps.deviatoric, m.kinetic, m.elastic, m.unbalanced, m.contacts,
      m.sliding));
}

void MeasuresLog::close() { impl_->file.close(); }

}  // namespace polydem
