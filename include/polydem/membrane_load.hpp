#pragma once
// The flexible membrane as a load on the packing (Sec. 2 of the reference paper,
// Eq. 4, Fig. 1, and the boundary damping of Eq. 5): a closed polygon through vertices
// of the outer grains, rebuilt as the packing deforms, carrying a uniform compressive
// traction with principal stresses sigma1 (vertical, axis 1) and sigma3 (horizontal,
// axis 3). docs/membrane.md.
#include <cstdint>
#include <vector>

#include "polydem/boundary_measures.hpp"
#include "polydem/membrane.hpp"
#include "polydem/world.hpp"

namespace polydem {

struct MembraneSettings {
  double theta_th = M_PI / 4.0;  ///< bending-angle threshold (the paper's table)
  /// Check period in steps. The membrane's vertices are grain vertices, so it follows
  /// the packing as a material polygon. Every `rebuild_every` steps it is checked, and
  /// rebuilt only when it no longer encloses the packing (a vertex of a grain near the
  /// boundary lies outside it by more than `escape_tol` x the mean grain radius).
  /// Rebuilding on a fixed clock instead would switch the load between nearly equal
  /// vertex sets and keep kicking a packing that is otherwise at rest (docs/membrane.md).
  std::uint64_t rebuild_every = 100;
  double escape_tol = 1e-3;
  /// Boundary damping rate of Eq. (5), f = -m_i gamma_b v_i on every grain touched by the
  /// membrane. The paper uses gamma_t; a negative value means "take gamma_t of the grain's
  /// material".
  double gamma_b = -1.0;
  /// Guard against a grain leaving the membrane (docs/membrane.md, "Guards"): at every
  /// check, a free grain whose centroid is farther than `escape_diameters` mean grain
  /// diameters (diameter = 2 x mean circumradius) from the centroid of every other grain
  /// has left the packing, and the run stops with a SimulationError naming it. 0 disables.
  double escape_diameters = 3.0;
};

/// Free grains whose centroid is farther than `distance` [m] from the centroid of every
/// other grain, ascending. O(P + N k) for P candidate pairs and k grains without a
/// partner within `distance` in the pair list (k = 0 in a packing).
std::vector<std::uint32_t> isolated_grains(const World& w, double distance);

class MembraneLoad final : public ExternalLoad {
 public:
  explicit MembraneLoad(MembraneSettings s = {}) : settings_(s) {}

  double sigma1 = 0.0;  ///< applied vertical stress [Pa], compression positive
  double sigma3 = 0.0;  ///< applied horizontal stress [Pa]

  void apply(World& w) override;
  /// Eq. (5), boundary damping f = -m_i gamma_b v_i, by backward Euler on each touched grain.
  double dissipate(World& w) override;

  /// Rebuilds the membrane from the current world vertices. Throws SimulationError
  /// ("membrane cannot be built: ...", with the grains at fault: those with non-finite
  /// vertices, or every grain when all vertices are collinear) instead of the
  /// std::invalid_argument of build_membrane.
  void rebuild(const World& w);
  /// Throws SimulationError when isolated_grains() finds a grain farther than
  /// settings().escape_diameters mean diameters from every other grain.
  void check_escape(const World& w) const { check_escape(w, w.time, w.step_count); }
  /// True when every vertex of the grains carrying the membrane, and of their contact
  /// neighbours, lies inside the membrane or within `escape_tol` x mean radius of it.
  bool encloses(const World& w) const;
  std::uint64_t rebuild_count() const { return rebuilds_; }
  const Membrane& membrane() const { return membrane_; }
  std::uint64_t built_at_step() const { return built_at_; }
  const MembraneSettings& settings() const { return settings_; }
  /// Membrane vertex positions and enclosed area in the current state.
  std::vector<Vec2> positions(const World& w) const;
  double area(const World& w) const;
  /// For checkpoints: restore an exact membrane and its build step.
  void restore(Membrane m, std::uint64_t built_at, std::uint64_t checked_at);
  std::uint64_t checked_at_step() const { return checked_at_; }

 private:
  // time and step reported by the guards: the state being built (inside a step, the
  // predicted state of step + 1, as the World's own guards report it).
  void build(const World& w, double time, std::uint64_t step);
  void check_escape(const World& w, double time, std::uint64_t step) const;
  // touched_ from membrane_, whenever it changes (build, restore): the boundary damping
  // runs every step over the grains carrying the membrane, which change only with it.
  void find_carriers();
  MembraneSettings settings_;
  Membrane membrane_;
  std::uint64_t built_at_ = 0;
  std::uint64_t checked_at_ = 0;
  std::uint64_t rebuilds_ = 0;
  std::vector<Vec2> pos_, force_;
  std::vector<Vec2> centres_;
  std::vector<std::uint32_t> touched_;  ///< grains carrying the membrane, sorted, each once
};

}  // namespace polydem
