#pragma once
// Small membrane-loaded specimens shared by the experiment and probe tests
// (tests/data/small_biaxial.toml: the paper's parameters on 8 x 8 grains).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "file_util.hpp"

#include "polydem/experiment.hpp"
#include "polydem/measures.hpp"
#include "polydem/specimen_checkpoint.hpp"

namespace polydem::test {

inline std::string small_experiment_path() { return std::string(POLYDEM_SOURCE_DIR) + "/tests/data/small_biaxial.toml"; }

inline ExperimentConfig small_experiment() { return load_experiment(small_experiment_path()); }

/// The sweep tests' experiment: paper.toml made tiny (6 x 6 grains, t0 = 50 t_s, 4
/// directions, 2 states x 2 samples), written to DIR/tiny.toml; returns its path.
inline std::string tiny_sweep_experiment(const std::filesystem::path& dir) {
  return edited_copy(std::filesystem::path(POLYDEM_SOURCE_DIR) / "examples" / "experiments" / "paper.toml",
                     {{"nx = 20", "nx = 6"},
                      {"ny = 20", "ny = 6"},
                      {"width = 0.02", "width = 0.006"},
                      {"height = 0.02", "height = 0.006"},
                      {"t0_over_ts = 1250.0", "t0_over_ts = 50.0"},
                      {"directions = 24", "directions = 4"}},
                     "\n[sweep]\np_over_p0 = [1.0]\nq_over_p = [0.1, 0.3]\nsamples = 2\n", dir / "tiny.toml");
}

/// The reload tests' experiment (tests/test_reload.cpp, test_stop_resume.cpp): 6 x 6
/// grains, t0 = 50 t_s, 4 reload directions (+ 45 degrees) of 40 samples.
inline std::string tiny_reload_experiment_text() {
  return R"(
[simulation]
dt_factor = 0.03
seed = 2

[[material]]
name = "grain"
density = 2600.0
kn = 160e6
kt_over_kn = 0.33
mu = 0.25
tr_over_ts = 0.1
gammat_over_gamman = 0.33

[sample]
nx = 6
ny = 6
width = 0.006
height = 0.006
seed = 2
shrink = 0.99

[membrane]
theta_th_deg = 45.0

[loading]
t0_over_ts = 50.0

[preparation]
p0_over_kn = 1e-3

[reload]
directions = 4
samples = 40
)";
}

/// The specimen after isotropic compression to p0 and, when q_over_p > 0, a constant-p
/// stage to q = q_over_p p0; each segment ends at equilibrium (stress_path.hpp). The last
/// segment's result is returned through `last`.
inline std::unique_ptr<Specimen> prepared_specimen(const ExperimentConfig& cfg, double q_over_p,
                                                   SegmentResult* last = nullptr) {
  auto s = make_specimen(cfg);
  std::vector<StressPoint> targets = {StressPoint{cfg.p0, cfg.p0}};
  if (q_over_p > 0.0) targets.push_back(StressPoint::from_pq(cfg.p0, q_over_p * cfg.p0));
  std::vector<SegmentResult> res;
  const StressPath::Event e = run_path(*s, cfg, targets, {}, &res);
  if (e != StressPath::Event::Finished) {
    ADD_FAILURE() << "preparation found no equilibrium: " << (res.empty() ? "" : res.back().reason);
    return nullptr;
  }
  if (last) *last = res.back();
  return s;
}

/// Bound on |internal - boundary| stress of a specimen near static equilibrium
/// (Experiments.IsotropicEquilibriumInternalStressEqualsApplied derives it): summed over
/// grains, sigma_internal - sigma_boundary = -(1/A) sum_i (x_i - x_0) (x) F_i exactly, F_i the
/// net force on grain i, so each component is at most (1/A) R_max N u <f_c>, with R_max the
/// largest distance of a free grain from their centroid, N the free grains, <f_c> the mean
/// contact force and u = force_tol the bound the equilibrium criterion puts on the mean
/// unbalanced force ratio (stress_path.hpp).
inline double love_weber_bound(const World& w, const Measures& m, double force_tol) {
  const Grains& g = w.grains;
  Vec2 c{0.0, 0.0};
  std::size_t n = 0;
  for (std::size_t i = 0; i < g.size(); ++i)
    if (g.motion[i] == Motion::Free) {
      c = c + g.position(i);
      ++n;
    }
  if (n == 0 || m.contacts == 0) return 0.0;
  c = c * (1.0 / static_cast<double>(n));
  double r_max = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i)
    if (g.motion[i] == Motion::Free) r_max = std::max(r_max, norm(g.position(i) - c));
  double f_sum = 0.0;
  for (std::size_t k = 0; k < w.pairs.size(); ++k)
    if (w.pairs.active[k]) f_sum += norm(w.pairs.force[k]);
  const double f_mean = f_sum / static_cast<double>(m.contacts);
  return r_max * static_cast<double>(n) * force_tol * f_mean / m.area;
}

/// A copy of `base` integrated with time step `dt`: the Gear scaled derivatives
/// r_k = dt^k/k! d^k r/dt^k are multiplied by (dt'/dt)^k, an exact change of variables, so
/// the copy is the same physical state (same positions, velocities, accelerations, ...).
/// Preparing a base at each dt would compare two different packings (the preparation is
/// chaotic), not two integrations of the same probe.
inline std::unique_ptr<Specimen> with_time_step(const Specimen& base, const ExperimentConfig& cfg, double dt) {
  auto s = clone_specimen(base, cfg);
  World& w = s->world;
  const double f = dt / w.dt();
  Grains g = w.grains;
  for (std::size_t i = 0; i < g.size(); ++i) {
    double fk = 1.0;
    for (int k = 0; k < gear::kOrder; ++k, fk *= f) {
      g.lin[i][static_cast<std::size_t>(k)] = g.lin[i][static_cast<std::size_t>(k)] * fk;
      g.ang[i][static_cast<std::size_t>(k)] *= fk;
    }
  }
  WorldSettings st = w.settings();
  st.dt = dt;
  World nw(std::move(g), w.materials(), st, World::KeepState{});
  nw.pairs = w.pairs;
  nw.broadphase = w.broadphase;
  nw.energies = w.energies;
  nw.time = w.time;
  nw.step_count = w.step_count;
  nw.loads = std::move(w.loads);
  MembraneLoad* load = s->membrane;
  return std::unique_ptr<Specimen>(new Specimen{std::move(nw), load, s->gauge});
}

}  // namespace polydem::test
