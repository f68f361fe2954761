#pragma once
// The whole-step benchmark scene (docs/performance.md, "Whole step"): a dense Voronoi
// packing of side x side grains (1 mm cells) under isotropic membrane stress.
//
// Loaded state: generate the exact tessellation (shrink = 1, zero-area contacts), then
// enlarge every grain about its centroid by 1.0005, so that neighbours overlap by
// ~0.05 % of a grain size, as under a pressure p ~ 5e-4 k_n. The membrane carries
// sigma1 = sigma3 = 5e-4 k_n. Paper parameters: k_n = 160e6, k_t = 0.33 k_n, mu = 0.25,
// density 2600, gamma_n = 10 / t_s, gamma_t = 0.33 gamma_n, t_s = sqrt(<m> / k_n),
// dt = 0.03 t_s. The packing is then settled for `settle` steps before anything is timed.
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "polydem/membrane_load.hpp"
#include "polydem/polygon.hpp"
#include "polydem/voronoi.hpp"
#include "polydem/world.hpp"

namespace polydem::bench {

struct StepSceneOptions {
  int side = 20;
  std::uint64_t seed = 1;
  double enlarge = 1.0005;
  std::uint64_t settle = 200;
  std::size_t parallel_min_grains = WorldSettings{}.parallel_min_grains;
};

inline std::unique_ptr<World> make_step_world(const StepSceneOptions& so) {
  std::vector<std::vector<Vec2>> polys;
  {
    VoronoiOptions o;
    o.nx = o.ny = so.side;
    o.width = o.height = 1e-3 * so.side;
    o.seed = so.seed;
    o.shrink = 1.0;
    polys = generate_voronoi(o).grains;
  }
  double area = 0.0;
  for (auto& p : polys) {
    const Vec2 c = polygon_centroid(p);
    for (Vec2& v : p) v = c + (v - c) * so.enlarge;
    area += polygon_area(p);
  }
  Material m;
  m.density = 2600.0;
  m.contact.kn = 160e6;
  m.contact.kt = 0.33 * m.contact.kn;
  m.contact.mu = 0.25;
  const double mean_mass = m.density * area / static_cast<double>(polys.size());
  const double ts = std::sqrt(mean_mass / m.contact.kn);
  m.contact.gamma_n = 10.0 / ts;
  m.contact.gamma_t = 0.33 * m.contact.gamma_n;
  WorldSettings ws;
  ws.dt = 0.03 * ts;
  ws.parallel_min_grains = so.parallel_min_grains;
  Grains g;
  std::size_t vertices = 0;
  for (const auto& p : polys) vertices += p.size();
  g.reserve(polys.size(), vertices);
  for (const auto& p : polys) g.add(p, m.density, 0, Motion::Free, {}, 0.0, ws.dt);
  polys.clear();
  polys.shrink_to_fit();
  auto w = std::make_unique<World>(std::move(g), std::vector<Material>{m}, ws);
  auto load = std::make_unique<MembraneLoad>();
  load->sigma1 = load->sigma3 = 5e-4 * m.contact.kn;
  w->loads.push_back(std::move(load));
  w->initialize_accelerations();
  w->run(so.settle);
  w->profile = StepProfile{};
  return w;
}

}  // namespace polydem::bench
