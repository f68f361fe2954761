#include "polydem/measures.hpp"

#include <vector>

namespace polydem {

Measures measure(const World& w, const MembraneLoad& load, const StrainGauge& gauge) {
  Measures m;
  const Grains& g = w.grains;
  const std::vector<Vec2> pos = load.positions(w);
  m.area = membrane_area(pos);
  m.sigma1 = load.sigma1;
  m.sigma3 = load.sigma3;
  const StressVector sv = stress_vector(m.sigma1, m.sigma3);
  m.p = sv.p;
  m.q = sv.q;
  std::vector<Vec2> f(pos.size());
  membrane_forces(pos, load.sigma1, load.sigma3, f);
  if (m.area > 0.0) m.boundary = boundary_stress(pos, f, m.area);

  std::vector<Vec2> branches, forces;
  branches.reserve(w.pairs.size() + pos.size());
  forces.reserve(w.pairs.size() + pos.size());
  double contact_force_sum = 0.0;
  for (std::size_t p = 0; p < w.pairs.size(); ++p) {
    if (!w.pairs.active[p]) continue;
    const std::uint32_t i = PairList::first(w.pairs.key(p));
    const std::uint32_t j = PairList::second(w.pairs.key(p));
    branches.push_back(g.position(i) - g.position(j));
    forces.push_back(w.pairs.force[p]);
    contact_force_sum += norm(w.pairs.force[p]);
    ++m.contacts;
    if (w.pairs.active[p] == PairList::kSliding) ++m.sliding;
  }
  const Membrane& mem = load.membrane();
  for (std::size_t k = 0; k < pos.size(); ++k) {
    const std::uint32_t i = mem.vertices[k].grain;
    branches.push_back(g.position(i) - pos[k]);
    forces.push_back(f[k]);
  }
  if (m.area > 0.0) m.internal = love_weber_stress(branches, forces, m.area);

  m.strain = gauge.total(w);
  m.eps = strain_vector(m.strain);
  m.kinetic = w.energies.kinetic();
  m.elastic = w.energies.elastic();

  double net = 0.0;
  std::size_t nfree = 0;
  for (std::size_t i = 0; i < g.size(); ++i)
    if (g.motion[i] == Motion::Free) {
      net += norm(g.force[i]);
      ++nfree;
    }
  if (m.contacts > 0 && nfree > 0 && contact_force_sum > 0.0)
    m.unbalanced = (net / static_cast<double>(nfree)) / (contact_force_sum / static_cast<double>(m.contacts));
  return m;
}

}  // namespace polydem
