#pragma once
// Load-unload stress probes (Bardet; paper Fig. 2, model.md §7.2). From one saved
// equilibrium state sigma, a probe in direction theta of the (p, q) plane loads to
// sigma + d sigma, d sigma = |d sigma| (cos theta, sin theta), recording the strain
// d eps at equilibrium, then unloads back to sigma, recording the remaining strain
// d eps^p; d eps^e = d eps - d eps^p. The schedule is fixed (ramp t_0, relax, ramp back,
// relax: ProbeSpec), and with drift correction the strains of a null probe (d sigma = 0,
// same schedule) are subtracted, time for time, so that the slow creep of the base state
// is not counted as plastic strain. Every probe starts from a copy of the same state,
// so probes are independent units of work and their results do not depend on the order
// or the parallelism in which they run.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "polydem/envelope.hpp"
#include "polydem/experiment.hpp"
#include "polydem/parallel_units.hpp"

namespace polydem {

struct ProbeSample {
  int phase = 0;  ///< 0 loading, 1 unloading
  double time = 0.0;  ///< since the probe started [s]
  double dp = 0.0, dq = 0.0;            ///< applied stress minus the base state [Pa]
  double deps_v = 0.0, deps_gamma = 0.0;  ///< strain since the base state (Eq. 12)
};

struct ProbeOutcome {
  ProbeResult result;  ///< theta, |d sigma|, d eps, d eps^p (drift-corrected when asked)
  Vec2 raw_deps, raw_deps_p;  ///< before drift correction
  double unbalanced = 0.0;    ///< unbalanced force ratio at the end of the probe
  /// The probe ran to its end. A probe that goes unphysical does not return: run_probe
  /// throws a SpecimenError (crash_report.hpp) carrying its copy of the specimen.
  bool ok = false;
  std::string reason;  ///< why not (kept for the output format; empty)
  std::uint64_t steps = 0;
  std::vector<ProbeSample> path;
};

/// Runs one probe on a copy of `base` (which is not modified). Throws Interrupted
/// (run_control.hpp) at the next step once a stop was requested.
ProbeOutcome run_probe(const Specimen& base, const ExperimentConfig& cfg, double theta, double amplitude);

/// Runs probes in `thetas` with up to `jobs` concurrent threads (one simulation per
/// thread); the result vector is in the order of `thetas` whatever `jobs` is. With
/// drift correction the null probe runs as one more unit and `null_out` receives it.
/// When probes go unphysical, the SpecimenError of the lowest index (the null probe
/// last) is rethrown, whatever `jobs` is (parallel_units.hpp). With `store`, units
/// finished earlier (the null probe is unit thetas.size()) are loaded instead of run
/// and every unit finished now is saved.
std::vector<ProbeOutcome> run_probes(const Specimen& base, const ExperimentConfig& cfg, const std::vector<double>& thetas,
                                     double amplitude, int jobs, ProbeOutcome* null_out = nullptr,
                                     const std::function<void(std::size_t done, std::size_t total)>& on_done = {},
                                     const UnitStore<ProbeOutcome>* store = nullptr);

/// Bit-exact binary encoding of an outcome (the raw, uncorrected one a unit produces).
std::string encode_probe_outcome(const ProbeOutcome& o);
/// Inverse of encode_probe_outcome; `file` names the source in InputErrors.
ProbeOutcome decode_probe_outcome(const std::string& bytes, const std::string& file);

/// The N equally spaced directions theta_k = 2 pi k / N.
std::vector<double> probe_directions(int n);

}  // namespace polydem
