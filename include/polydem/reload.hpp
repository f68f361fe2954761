#pragma once
// Load-unload-reload test (Tatsuoka & Ishihara; paper Sec. 3, Figs. 4-5; model.md §7.5;
// docs/experiments.md, "Load-unload-reload").
//
// Procedure: isotropic p0; axial loading at constant sigma3 (dp = dq, 45 degrees in the
// (p, q) plane) from (p0, 0) to the yield state (p0 + q1, q1), q1 = q_over_p p0; unloading
// along the same line to (p0 + q1 - delta p, q1 - delta p), delta p = unload_over_p p0.
// Both with equilibrium holds (stress_path.hpp). From that common state (saved once), a
// reload in direction theta of the (p, q) plane is a slow linear ramp of the applied
// stress, Delta sigma(t) = |Delta sigma|(t) (cos theta, sin theta), from 0 to
// amplitude_over_p p0 over ramp_over_t0 t_0, recording `samples` points (|Delta sigma|,
// Delta p, Delta q, Delta eps_v, Delta eps_gamma) with strains measured from the reload
// start. A null reload (Delta sigma = 0, same schedule) runs as one more unit and its
// strains are subtracted time for time (drift correction, as for probes). Along the 45
// degree reload the old yield point is passed at |Delta sigma| = sqrt(2) delta p.
// Each reload starts from a copy of the same state: units are independent, results do
// not depend on the order or the parallelism.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "polydem/experiment.hpp"
#include "polydem/parallel_units.hpp"
#include "polydem/vec2.hpp"
#include "polydem/yield_detector.hpp"

namespace polydem {

struct ReloadSample {
  std::uint64_t index = 0;  ///< 0 = reload start, then 1..samples
  double time = 0.0;        ///< since the reload started [s]
  double dsigma = 0.0;      ///< |Delta sigma| of the applied stress [Pa]
  double dp = 0.0, dq = 0.0;             ///< applied stress minus the start state [Pa]
  double deps_v = 0.0, deps_gamma = 0.0; ///< strain since the start (drift-corrected)
  double raw_deps_v = 0.0, raw_deps_gamma = 0.0;  ///< before drift correction
  double unbalanced = 0.0;
};

struct ReloadCurve {
  double theta = 0.0;  ///< radians
  bool ok = false;
  std::string reason;
  std::uint64_t steps = 0;
  std::vector<ReloadSample> samples;  ///< samples[0] is the start (all zero)
};

/// The reload directions: theta_k = 2 pi k / n, with exactly pi/4 inserted in order
/// (not duplicated when already present).
std::vector<double> reload_directions(int n);

/// One reload of amplitude `amplitude` [Pa] in direction theta on a copy of `base`.
ReloadCurve run_reload(const Specimen& base, const ExperimentConfig& cfg, double theta, double amplitude);

/// All reloads with up to `jobs` threads; the result is in the order of `thetas`. A
/// reload that goes unphysical throws a SpecimenError (crash_report.hpp) with its copy
/// of the specimen; of several, the lowest index is rethrown (parallel_units.hpp).
/// With cfg.reload.drift_correction the null reload runs too (unit thetas.size()) and is
/// subtracted. With `store`, units finished earlier are loaded instead of run and every
/// unit finished now is saved (parallel_units.hpp). A stop request abandons running
/// reloads at their next step (Interrupted, run_control.hpp).
std::vector<ReloadCurve> run_reloads(const Specimen& base, const ExperimentConfig& cfg,
                                     const std::vector<double>& thetas, double amplitude, int jobs,
                                     ReloadCurve* null_out = nullptr, const UnitStore<ReloadCurve>* store = nullptr);

/// Bit-exact binary encoding of a curve as a unit produces it (before drift correction).
std::string encode_reload_curve(const ReloadCurve& c);
/// Inverse of encode_reload_curve; `file` names the source in InputErrors.
ReloadCurve decode_reload_curve(const std::string& bytes, const std::string& file);

/// The strain point of a curve at stress level `level` by linear interpolation between the
/// two samples bracketing it (s = |Delta sigma| nondecreasing along the curve); nullopt
/// when the level lies outside [s_0, s_last]. Exact for curves linear between samples.
std::optional<Vec2> strain_at_level(std::span<const double> s, std::span<const double> ev,
                                    std::span<const double> eg, double level);

/// Detector inputs of a curve (docs/experiments.md): x = |Delta sigma| and
/// y = |Delta eps| (primary) or y = Delta eps . (cos theta, sin theta) (secondary), over the
/// samples with |Delta sigma| >= min_stress and > 0 (strictly increasing along the ramp).
struct YieldInput {
  std::vector<double> stress, strain_abs, strain_along;
};
YieldInput yield_input(const ReloadCurve& c, double min_stress = 0.0);

}  // namespace polydem
