#include "polydem/membrane_load.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace polydem {

namespace {

double mean_radius(const Grains& g) {
  double r = 0.0;
  for (double x : g.radius) r += x;
  return r / static_cast<double>(std::max<std::size_t>(1, g.size()));
}

}  // namespace

void MembraneLoad::rebuild(const World& w) { build(w, w.time, w.step_count); }

void MembraneLoad::build(const World& w, double time, std::uint64_t step) {
  MembraneOptions o;
  o.theta_th = settings_.theta_th;
  try {
    membrane_ = build_membrane(w.grains.world_vertices, w.grains.vert_offset, o);
  } catch (const std::invalid_argument& e) {
    // build_membrane refuses non-finite vertices and an all-collinear vertex set; any
    // valid grain (scene validation: convex, non-degenerate) has three non-collinear
    // vertices, so only a state gone bad gets here: a run-time error, not an input one.
    const Grains& g = w.grains;
    std::vector<std::uint32_t> bad;
    for (std::uint32_t i = 0; i < g.size(); ++i)
      for (const Vec2& x : g.world(i))
        if (!std::isfinite(x.x) || !std::isfinite(x.y)) {
          bad.push_back(i);
          break;
        }
    if (bad.empty())
      for (std::uint32_t i = 0; i < g.size(); ++i) bad.push_back(i);
    throw SimulationError(std::string("membrane cannot be built: ") + e.what(), std::move(bad), time, step);
  }
  built_at_ = w.step_count;
  checked_at_ = w.step_count;
  ++rebuilds_;
  find_carriers();
}

void MembraneLoad::find_carriers() {
  touched_.clear();
  for (const MembraneVertex& mv : membrane_.vertices) touched_.push_back(mv.grain);
  std::sort(touched_.begin(), touched_.end());
  touched_.erase(std::unique(touched_.begin(), touched_.end()), touched_.end());
}

void MembraneLoad::restore(Membrane m, std::uint64_t built_at, std::uint64_t checked_at) {
  membrane_ = std::move(m);
  built_at_ = built_at;
  checked_at_ = checked_at;
  find_carriers();
}

std::vector<std::uint32_t> isolated_grains(const World& w, double distance) {
  const Grains& g = w.grains;
  const double d2 = distance * distance;
  // Fast path: a candidate pair (within the skin at the last list build) usually shows
  // that a grain has a neighbour within `distance`; only the others are searched.
  std::vector<std::uint8_t> near(g.size(), 0);
  for (std::uint64_t k : w.pairs.keys()) {
    const std::uint32_t i = PairList::first(k), j = PairList::second(k);
    if (near[i] && near[j]) continue;
    if (norm2(g.position(i) - g.position(j)) <= d2) near[i] = near[j] = 1;
  }
  std::vector<std::uint32_t> out;
  for (std::uint32_t i = 0; i < g.size(); ++i) {
    if (near[i] || g.motion[i] != Motion::Free) continue;
    bool alone = true;
    for (std::uint32_t j = 0; j < g.size() && alone; ++j)
      alone = j == i || norm2(g.position(i) - g.position(j)) > d2;  // NaN: not "alone" (the NaN guard's case)
    if (alone && g.size() > 1) out.push_back(i);
  }
  return out;
}

void MembraneLoad::check_escape(const World& w, double time, std::uint64_t step) const {
  if (!(settings_.escape_diameters > 0.0)) return;
  const double distance = settings_.escape_diameters * 2.0 * mean_radius(w.grains);
  std::vector<std::uint32_t> gone = isolated_grains(w, distance);
  if (gone.empty()) return;
  throw SimulationError(fmt::format("grain left the membrane: its centroid is farther than {:.3g} m ({:g} mean grain "
                                    "diameters) from every other grain",
                                    distance, settings_.escape_diameters),
                        std::move(gone), time, step);
}

namespace {

// Distance from x to segment [a, b].
double segment_distance(Vec2 x, Vec2 a, Vec2 b) {
  const Vec2 d = b - a;
  const double l2 = norm2(d);
  const double t = l2 > 0.0 ? std::clamp(dot(x - a, d) / l2, 0.0, 1.0) : 0.0;
  return norm(x - (a + d * t));
}

// Inside (crossing number) or within `tol` of the closed polygon `poly`.
bool inside_or_near(Vec2 x, const std::vector<Vec2>& poly, double tol) {
  bool in = false;
  const std::size_t n = poly.size();
  for (std::size_t k = 0, l = n - 1; k < n; l = k++) {
    const Vec2 a = poly[l], b = poly[k];
    if ((a.y > x.y) != (b.y > x.y) && x.x < a.x + (x.y - a.y) / (b.y - a.y) * (b.x - a.x)) in = !in;
  }
  if (in) return true;
  for (std::size_t k = 0, l = n - 1; k < n; l = k++)
    if (segment_distance(x, poly[l], poly[k]) <= tol) return true;
  return false;
}

}  // namespace

bool MembraneLoad::encloses(const World& w) const {
  const Grains& g = w.grains;
  if (membrane_.vertices.size() < 3) return false;
  const std::vector<Vec2> poly = positions(w);
  // Grains that can leave first: those carrying the membrane and their contact partners.
  std::vector<std::uint8_t> near(g.size(), 0);
  for (const MembraneVertex& v : membrane_.vertices) near[v.grain] = 1;
  for (std::size_t p = 0; p < w.pairs.size(); ++p) {
    if (!w.pairs.active[p]) continue;
    const std::uint32_t i = PairList::first(w.pairs.key(p)), j = PairList::second(w.pairs.key(p));
    if (near[i] == 1 || near[j] == 1) near[i] = near[j] = near[i] | near[j] | 2;
  }
  const double tol = settings_.escape_tol * mean_radius(g);
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!near[i]) continue;
    for (const Vec2& x : g.world(i))
      if (!inside_or_near(x, poly, tol)) return false;
  }
  return true;
}

std::vector<Vec2> MembraneLoad::positions(const World& w) const {
  return membrane_positions(membrane_, w.grains.world_vertices, w.grains.vert_offset);
}

double MembraneLoad::area(const World& w) const { return membrane_area(positions(w)); }

void MembraneLoad::apply(World& w) {
  // apply() runs inside a step, on the predicted state of step + 1.
  const double t = w.time + w.dt();
  const std::uint64_t step = w.step_count + 1;
  if (membrane_.vertices.empty()) {
    build(w, t, step);
  } else if (w.step_count >= checked_at_ + settings_.rebuild_every) {
    checked_at_ = w.step_count;
    // Before the rebuild: the membrane would otherwise be stretched out to the grain.
    check_escape(w, t, step);
    if (!encloses(w)) build(w, t, step);
  }
  Grains& g = w.grains;
  membrane_positions(membrane_, g.world_vertices, g.vert_offset, pos_);
  force_.assign(pos_.size(), Vec2{});
  membrane_forces(pos_, sigma1, sigma3, force_);  // Eq. (4)
  // Only the centres of the grains carrying the membrane are read.
  centres_.resize(g.size());
  for (const MembraneVertex& mv : membrane_.vertices) centres_[mv.grain] = g.position(mv.grain);
  apply_membrane_forces(membrane_, pos_, force_, centres_, g.force, g.torque);
}

double MembraneLoad::dissipate(World& w) {
  Grains& g = w.grains;
  const double dt = w.dt();
  double removed = 0.0;
  for (std::uint32_t i : touched_) {
    if (g.motion[i] != Motion::Free) continue;
    const double gamma =
        settings_.gamma_b >= 0.0 ? settings_.gamma_b : w.materials()[g.material[i]].contact.gamma_t;
    const double keep = 1.0 / (1.0 + gamma * dt);
    const Vec2 v0 = g.lin[i][1] / dt;
    removed += 0.5 * g.mass[i] * norm2(v0) * (1.0 - keep * keep);
    g.lin[i][1] *= keep;
  }
  return removed;
}

}  // namespace polydem
