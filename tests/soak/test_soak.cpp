// Soak tier (docs/testing.md "Soak tier", issue 6 point 6): one small membrane-loaded
// sample (tests/data/small_biaxial.toml, 8 x 8 grains) driven through many load-unload
// cycles in stress space, at least 10^6 integration steps, checking throughout that
//   1. the energy books close (energy.hpp: work of the membrane = elastic + kinetic +
//      dissipated by damping and friction),
//   2. at every equilibrium the boundary stress (Eq. 6) is the applied one and the internal
//      Love-Weber stress agrees with it within the bound of
//      Experiments.IsotropicEquilibriumInternalStressEqualsApplied,
//   3. memory stays flat (VmRSS, pair list and world containers bounded),
//   4. the strain at the recurring isotropic state p0 does not run away.
// A defect that only shows after many steps (a leak, a slowly diverging book, a history
// that is never pruned, a membrane that ratchets the sample) is what this tier is for.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../experiment_support.hpp"

namespace {

using namespace polydem;

/// Resident set size of this process [bytes], from /proc/self/status (Linux).
std::int64_t vm_rss_bytes() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) {
      std::istringstream s(line.substr(6));
      std::int64_t kib = -1;
      s >> kib;
      return kib * 1024;
    }
  return -1;
}

/// The energy scale the book error is measured against: the energy that has passed
/// through the sample, i.e. everything the books say went in (stored + dissipated).
double throughput(const Energies& e) {
  return e.kinetic() + e.elastic() + e.dissipated_damping + e.dissipated_friction;
}

/// One load-unload cycle from the isotropic state p0 (Sec. 3 of the paper: loading and
/// unloading in stress space): compression at constant p to q = 0.3 p0 (half of the peak
/// q/p ~ 0.6 of this sample, BiaxialCurveMatchesReferenceAndIsPhysical), unload; extension
/// to q = -0.3 p0, unload; isotropic load to 1.3 p0, unload.
std::vector<StressPoint> load_unload_cycle(double p0) {
  const double qa = 0.3 * p0, pb = 1.3 * p0;
  return {StressPoint::from_pq(p0, qa),  StressPoint::from_pq(p0, 0.0), StressPoint::from_pq(p0, -qa),
          StressPoint::from_pq(p0, 0.0), StressPoint::from_pq(pb, 0.0), StressPoint::from_pq(p0, 0.0)};
}

struct CycleBooks {
  double worst_error = 0.0;  ///< max over the cycle of |balance - balance at its start| [J/m]
  double throughput = 0.0;   ///< increase of the throughput over the cycle [J/m]
  std::uint64_t steps = 0;
};

CycleBooks run_cycle(Specimen& s, const ExperimentConfig& cfg) {
  CycleBooks c;
  World& w = s.world;
  const double b0 = w.energies.balance(), t0 = throughput(w.energies);
  const std::uint64_t n0 = w.step_count;
  StressPath path(w, *s.membrane, s.gauge, load_unload_cycle(cfg.p0), cfg.path);
  StressPath::Event e = StressPath::Event::None;
  while (e != StressPath::Event::Finished && e != StressPath::Event::Failed) {
    e = path.step();
    c.worst_error = std::max(c.worst_error, std::fabs(w.energies.balance() - b0));
  }
  EXPECT_EQ(e, StressPath::Event::Finished);
  c.throughput = throughput(w.energies) - t0;
  c.steps = w.step_count - n0;
  return c;
}

}  // namespace

// Why the energy tolerance. err = balance - balance0 (energy.hpp) has two parts:
//  (a) geometric, not accumulating: with the area-based normal force (Eq. 1),
//      f_n = k_n A / L, a normal approach d(delta) changes the overlap by dA = L d(delta), so
//      the work stored is dE = f_n d(delta) = k_n dx_n (d dx_n + dx_n dL / L), while the books
//      store 1/2 k_n dx_n^2 (dE_b = k_n dx_n d dx_n): the difference is 2 E_b d(ln L). Flat
//      contacts (L fixed): none; a corner pressed into an edge (triangular overlap, L and
//      dx_n proportional to delta): the stored work is 2 E_b, i.e. the books lack E_b. So
//      |err| can reach the booked elastic energy E_el of the state, and it returns with it
//      when the contacts unload: a state quantity, not a drift.
//  (b) accumulating: the path dependence of (a) when L changes by sliding or rolling, and
//      the integrator (work booked with the force of the predicted state, damping split
//      from the force evaluation: O(dt) per step). Soak.EnergyBookErrorOrderInTimeStep
//      shows that halving dt does not shrink the error: (a) dominates.
// Band: |err| <= E_el + kBookTol T, T the throughput (stored + dissipated). kBookTol = 2 %:
// measured, the error changes by ~1 % of the throughput added over 30 cycles (printed,
// docs/testing.md "Soak tier"); a defect of the books is a fraction of order one of a book
// (friction is ~10 % of T on this path, damping ~87 %, elastic ~3 %) and the negative
// control (friction dropped) must break the band. The same 2 % bounds the change of err
// between returns to the same stress point (p0, 0), where (a) is nearly the same.
constexpr double kBookTol = 0.02;
constexpr std::uint64_t kMinSteps = 1'000'000;
constexpr std::uint64_t kSampleEvery = 1000;  // energy books checked every kSampleEvery steps

TEST(Soak, MillionStepsOfLoadUnloadCyclesKeepBooksStressesAndMemory) {
  const ExperimentConfig cfg = test::small_experiment();
  const double p0 = cfg.p0;
  auto s = make_specimen(cfg);
  ASSERT_TRUE(s);
  World& w = s->world;
  const double balance0 = w.energies.balance();
  const std::uint64_t step0 = w.step_count;

  const std::vector<StressPoint> cycle = load_unload_cycle(p0);

  double worst_book = 0.0, worst_book_at = 0.0;       // max |err| / band
  double min_err_over_el = 0.0, max_err_over_t = -1.0;
  std::vector<double> err_at_p0, t_at_p0;             // err and throughput at each return to (p0, 0)
  double worst_stress = 0.0;                          // max |internal - boundary| / bound
  double worst_boundary = 0.0;                        // max |boundary - applied| / p
  std::size_t equilibria = 0, max_pairs = 0, min_pairs = SIZE_MAX, max_pair_capacity = 0;
  std::vector<double> eps_v_at_p0;                    // eps_v at each return to (p0, 0)
  std::int64_t rss_after_first = -1;
  std::size_t pairs_after_first = 0;
  int cycles = 0;

  auto check_books = [&](const char* where) {
    const Energies& e = w.energies;
    const double err = e.balance() - balance0;
    const double band = e.elastic() + kBookTol * throughput(e);
    if (band <= 0.0) return;
    if (std::fabs(err) / band > worst_book) {
      worst_book = std::fabs(err) / band;
      worst_book_at = static_cast<double>(w.step_count - step0);
    }
    min_err_over_el = std::min(min_err_over_el, err / std::max(e.elastic(), 1e-300));
    max_err_over_t = std::max(max_err_over_t, err / throughput(e));
    ASSERT_LE(std::fabs(err), band) << where << " at step " << w.step_count << ": balance error " << err
                                    << " J/m, elastic " << e.elastic() << ", throughput " << throughput(e);
  };

  // At an equilibrium: Eq. (6) gives the applied stress to round-off, and the Love-Weber
  // stress differs from it by at most (1/A) R_max N u <f_c> (test_experiments.cpp derives
  // it), u < force_tol by the equilibrium criterion.
  auto check_equilibrium = [&](const SegmentResult& r, const StressPoint& target) {
    ASSERT_TRUE(r.equilibrium) << "segment " << r.segment << ": " << r.reason;
    const Measures m = measure(w, *s->membrane, s->gauge);
    ASSERT_DOUBLE_EQ(m.sigma1, target.sigma1);
    ASSERT_DOUBLE_EQ(m.sigma3, target.sigma3);
    const double bnd = std::max({std::fabs(m.boundary.xx - target.sigma3), std::fabs(m.boundary.yy - target.sigma1),
                                 std::fabs(m.boundary.xy)});
    worst_boundary = std::max(worst_boundary, bnd / p0);
    ASSERT_LE(bnd, 1e-12 * p0) << "Eq. (6) at step " << w.step_count;
    const double tol = test::love_weber_bound(w, m, cfg.path.force_tol);
    ASSERT_LT(tol, 0.02 * p0) << "bound not informative";
    const double d = std::max({std::fabs(m.internal.xx - m.boundary.xx), std::fabs(m.internal.yy - m.boundary.yy),
                               std::fabs(m.internal.xy - m.boundary.xy), std::fabs(m.internal.skew)});
    worst_stress = std::max(worst_stress, d / tol);
    ASSERT_LE(d, tol) << "internal vs boundary stress at step " << w.step_count << " (bound " << tol / p0 << " p0)";
    ++equilibria;
  };

  auto run_segments = [&](const std::vector<StressPoint>& targets) {
    StressPath path(w, *s->membrane, s->gauge, targets, cfg.path);
    std::size_t done = 0;
    for (;;) {
      const StressPath::Event e = path.step();
      if ((w.step_count - step0) % kSampleEvery == 0) {
        check_books("sample");
        if (::testing::Test::HasFatalFailure()) return;
        max_pairs = std::max(max_pairs, w.pairs.size());
        min_pairs = std::min(min_pairs, w.pairs.size());
        max_pair_capacity = std::max(max_pair_capacity, w.pairs.keys().capacity());
        if ((w.step_count - step0) % 100000 == 0) {
          const Energies& en = w.energies;
          std::cout << "[ info ] step " << w.step_count - step0 << ": balance error " << en.balance() - balance0
                    << " J/m, throughput " << throughput(en) << ", work " << en.work_external << ", elastic "
                    << en.elastic() << ", kinetic " << en.kinetic() << ", damping " << en.dissipated_damping
                    << ", friction " << en.dissipated_friction << std::endl;
        }
      }
      if (e == StressPath::Event::Failed) {
        FAIL() << "no equilibrium at step " << w.step_count << ": " << path.results().back().reason;
      }
      while (done < path.results().size()) {
        const SegmentResult& r = path.results()[done];
        check_equilibrium(r, targets[r.segment]);
        check_books("equilibrium");
        if (::testing::Test::HasFatalFailure()) return;
        if (targets[r.segment].sigma1 == p0 && targets[r.segment].sigma3 == p0) {
          eps_v_at_p0.push_back(r.measures.eps.volumetric);
          err_at_p0.push_back(w.energies.balance() - balance0);
          t_at_p0.push_back(throughput(w.energies));
        }
        ++done;
      }
      if (e == StressPath::Event::Finished) return;
    }
  };

  // Isotropic compression from zero to p0, then cycles until 10^6 steps have been made.
  run_segments({StressPoint{p0, p0}});
  ASSERT_FALSE(HasFatalFailure());
  while (w.step_count - step0 < kMinSteps) {
    run_segments(cycle);
    ASSERT_FALSE(HasFatalFailure()) << "in cycle " << cycles;
    ++cycles;
    if (cycles == 1) {
      // After the first cycle every container has met its working size.
      rss_after_first = vm_rss_bytes();
      pairs_after_first = w.pairs.size();
    }
  }
  const std::uint64_t steps = w.step_count - step0;
  const std::int64_t rss_end = vm_rss_bytes();
  ASSERT_GE(steps, kMinSteps);

  // Memory stays flat: nothing in the step allocates per step or per contact created.
  // 1 MiB is > 10 times the state of this sample (64 grains, ~150 pairs: tens of KiB), so
  // any leak proportional to steps (10^6) or to contacts made and broken shows, while the
  // allocator's own bookkeeping does not.
  ASSERT_GT(rss_after_first, 0) << "no /proc/self/status";
  EXPECT_LE(rss_end - rss_after_first, 1 << 20) << "VmRSS after cycle 1: " << rss_after_first << " B, at the end: " << rss_end;
  // The pair list holds candidates within the skin only: bounded by a few per grain.
  const std::size_t grains = w.grains.size();
  EXPECT_LE(max_pairs, 4 * grains);
  EXPECT_LE(w.pairs.keys().capacity(), 2 * max_pairs + 64);
  EXPECT_EQ(w.loads.size(), 1u);

  // The state at the recurring point (p0, 0) does not run away: granular samples ratchet
  // under cyclic loading (plastic strain per cycle), but the ratchet of a stable sample
  // well below its failure surface decays or stays steady, it does not grow. Compared:
  // the mean eps_v change per return over the last quarter of the returns against the
  // first quarter (after the first cycle: the first loading compacts the packing).
  ASSERT_GE(eps_v_at_p0.size(), 8u);
  const std::size_t n = eps_v_at_p0.size(), qn = n / 4;
  const double early = std::fabs(eps_v_at_p0[qn] - eps_v_at_p0[1]) / static_cast<double>(qn - 1);
  const double late = std::fabs(eps_v_at_p0[n - 1] - eps_v_at_p0[n - 1 - qn]) / static_cast<double>(qn);
  EXPECT_LE(late, std::max(early, 1e-7)) << "ratchet per return: early " << early << ", late " << late;
  EXPECT_LT(std::fabs(eps_v_at_p0.back()), cfg.path.fail_strain);

  // The error does not accumulate: between the first return to (p0, 0) after cycle 1 and
  // the last one it changes by at most kBookTol of the throughput added in between.
  const double drift = std::fabs(err_at_p0.back() - err_at_p0[1]), added = t_at_p0.back() - t_at_p0[1];
  EXPECT_LE(drift, kBookTol * added) << "energy book drift over the cycles";

  // Negative control of the books: without the friction term the balance misses the
  // energy lost in Coulomb slip, which must break the band.
  const Energies& e = w.energies;
  const double band = e.elastic() + kBookTol * throughput(e);
  const double no_friction = std::fabs(e.balance() - e.dissipated_friction - balance0);
  EXPECT_GT(no_friction, band) << "the energy check would not notice missing friction";

  std::cout << "[ info ] steps " << steps << ", cycles " << cycles << ", equilibria " << equilibria
            << ", simulated time " << w.time << " s\n"
            << "[ info ] energy books: worst |err| / band " << worst_book << " (at step " << worst_book_at
            << "); err / E_el down to " << min_err_over_el << ", err / T up to " << max_err_over_t << "; final err "
            << e.balance() - balance0 << " J/m, band " << band << " (E_el " << e.elastic() << ", T " << throughput(e)
            << ", friction " << e.dissipated_friction << ", damping " << e.dissipated_damping
            << "); without friction |err| = " << no_friction << " (" << no_friction / band << " band)\n"
            << "[ info ] err at (p0, 0): after cycle 1 " << err_at_p0[1] << ", last " << err_at_p0.back() << ": drift "
            << drift << " J/m = " << drift / added << " of the throughput added (" << added << " J/m, tol " << kBookTol
            << ")\n"
            << "[ info ] stresses: worst |internal - boundary| / bound " << worst_stress << ", worst |boundary - applied| "
            << worst_boundary << " p0\n"
            << "[ info ] memory: VmRSS after cycle 1 " << rss_after_first / 1024 << " KiB, at the end " << rss_end / 1024
            << " KiB (growth " << (rss_end - rss_after_first) / 1024 << " KiB); pairs " << min_pairs << ".." << max_pairs
            << " (after cycle 1: " << pairs_after_first << ", capacity " << w.pairs.keys().capacity() << ")\n"
            << "[ info ] eps_v at (p0, 0): first " << eps_v_at_p0.front() << ", after cycle 1 " << eps_v_at_p0[1]
            << ", last " << eps_v_at_p0.back() << "; ratchet per return early " << early << ", late " << late << "\n";
}

// The order in dt of the book error (the reason of the band of the test above): the same
// prepared state (converted exactly to dt/2, test::with_time_step) runs one cycle at dt and
// at dt/2.
TEST(Soak, EnergyBookErrorOrderInTimeStep) {
  const ExperimentConfig cfg = test::small_experiment();
  auto base = test::prepared_specimen(cfg, 0.0);
  ASSERT_TRUE(base);
  auto a = clone_specimen(*base, cfg);
  auto b = test::with_time_step(*base, cfg, 0.5 * base->world.dt());
  const CycleBooks ca = run_cycle(*a, cfg), cb = run_cycle(*b, cfg);
  std::cout << "[ info ] one cycle at dt: worst error / throughput " << ca.worst_error / ca.throughput << " ("
            << ca.steps << " steps); at dt/2: " << cb.worst_error / cb.throughput << " (" << cb.steps << " steps)\n";
  // A first-order integrator error would halve; the geometric part (a) does not change.
  // The band of the soak test rests on (a) dominating: the error at dt/2 is more than
  // 3/4 of the error at dt.
  EXPECT_GT(cb.worst_error / cb.throughput, 0.75 * ca.worst_error / ca.throughput);
}
