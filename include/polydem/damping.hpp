#pragma once
// The viscous forces of Eq. (5), integrated as a stage of their own.
//
// Why not inside the Gear corrector: the paper's damping is strong (t_r/t_s = 0.1, so
// gamma_n = 10/t_s), and a velocity-dependent force evaluated on the Gear predictor is
// stable only for lambda dt < ~0.15, lambda the largest damping rate of the system
// (docs/physics.md, "Damping and the time step"). With the torque of the damping force
// about the grain centre, lambda reaches ~50-150/t_s in a dense Voronoi packing, which
// would force dt ~ 0.001 t_s. Here the damping is applied after the corrector as one
// impulse per contact, by backward Euler on the contact's own relative velocity:
//
//   u  = (v_i + w_i x l_i - v_j - w_j x l_j) . e          (Eq. 3, e = n or t)
//   W  = 1/m_i + (l_i x e)^2/I_i + 1/m_j + (l_j x e)^2/I_j (inverse mass at the contact)
//   x  = m gamma dt W,  m = (1/m_i + 1/m_j)^-1              (Eq. 5's effective mass)
//   J  = -m gamma dt u / (1 + x)                            (impulse on i along e)
//
// For small x this is the impulse of Eq. (5)'s force over the step, -m gamma u dt; for
// any x it removes kinetic energy, so the stage is unconditionally stable.
//
// Order (Gauss-Seidel): each impulse sees the velocities left by the previous ones.
// The contacts are visited colour by colour (ContactSchedule): a greedy colouring of the
// candidate pairs in key order, so that two pairs of one colour never share a grain.
// Within a colour the impulses are independent of each other, so they can run in any
// order and on any number of threads with the same bits; colours run in fixed order.
// The result is deterministic and independent of threads. The boundary damping of
// Eq. (5) is handled by the external loads' dissipate() hook in the same way.
#include <cstdint>
#include <vector>

#include "polydem/grains.hpp"
#include "polydem/material.hpp"
#include "polydem/pair_list.hpp"
#include "polydem/tail_stealing.hpp"

namespace polydem {

/// Orders derived from the candidate pair list, rebuilt only when the list changes
/// (Verlet rebuilds): the colour order of the damping sweep and, per grain, its pairs in
/// key order (the accumulate stage's gather list). Both are functions of the keys alone,
/// hence of neither threads nor timing.
class ContactSchedule {
 public:
  /// Rebuilds the orders if the pair keys, the number of grains or the grains' motion
  /// changed since the last call. The keys are recognised by the list's revision (every
  /// change of them draws a new one), the motion by a copy (1 B per grain): a copy of
  /// the keys was 28 B per grain of a 1 KiB budget (docs/performance.md, "Memory").
  void update(const PairList& pairs, const Grains& g);

  /// Pair indices grouped by colour, ascending within a colour; colour c < colours() is
  /// order[colour_start[c] .. colour_start[c+1]). Segment colours() (the last) holds the
  /// pairs that found no colour below kMaxColours; it is swept serially, after the rest.
  /// Two pairs of one colour never share a free grain.
  std::vector<std::uint32_t> order;
  std::vector<std::uint32_t> colour_start;
  /// Fixed blocks of the colour order (at most kBlock pairs, never straddling colours)
  /// for deterministic partial sums: block b is order[block_start[b] .. block_end[b]);
  /// the blocks of segment c are [colour_block[c], colour_block[c+1]).
  std::vector<std::uint32_t> block_start, block_end;
  std::vector<std::uint32_t> colour_block;
  /// Per grain, its pairs in ascending index: incident[incident_start[i] ..
  /// incident_start[i+1]); bit 31 set when the grain is the pair's second grain (j).
  std::vector<std::uint32_t> incident;
  std::vector<std::uint32_t> incident_start;
  static constexpr std::uint32_t kSecond = 0x80000000u;
  static constexpr unsigned kMaxColours = 63;  ///< colour 63 is the serial remainder
  static constexpr std::uint32_t kBlock = 128;
  std::size_t colours() const { return colour_start.size() < 2 ? 0 : colour_start.size() - 2; }

  /// Scratch of damp_contacts (not part of the orders): per grain, the Gear velocities,
  /// centre and inverse masses, one cache line each; per block, the energy removed.
  struct alignas(64) GrainState {
    double vx, vy, w, px, py, im, ii;
  };
  std::vector<GrainState> grain_state;
  std::vector<double> block_sum;
  /// The colours' blocks on the threads (tail_stealing.hpp).
  TailStealing stealing;

  std::size_t change_detector_bytes() const { return motion_.capacity(); }

 private:
  std::uint64_t revision_ = 0;
  std::size_t pair_count_ = std::size_t(-1);  ///< with revision_: a moved-from list differs
  std::vector<Motion> motion_;
  std::size_t grains_ = std::size_t(-1);
};

/// Applies the contact damping impulses to the Gear velocities of `g` for all active
/// pairs, stores each contact's mean viscous force (J/dt) in its history, and returns
/// the kinetic energy removed [J/m]. `schedule` must be up to date for `pairs`
/// (ContactSchedule::update; called here). With `parallel`, the colours' impulses run on
/// the OpenMP threads; the result is bit-identical either way.
double damp_contacts(Grains& g, PairList& pairs, const PairTable& table, double dt, ContactSchedule& schedule,
                     bool parallel = false);

namespace detail {
/// Testing hook: with false, damp_contacts sweeps every contact by the scalar code even
/// where the eight-lane AVX-512 sweep could run (both give the same bits; tested).
void set_damping_lanes(bool enabled);
/// Whether damp_contacts uses the eight-lane sweep now (AVX-512F present and allowed).
bool damping_lanes_in_use();
}  // namespace detail

}  // namespace polydem
