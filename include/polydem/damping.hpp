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
// The contacts are coloured (ContactSchedule): a greedy colouring of the candidate pairs
// in key order, so that two pairs of one colour never share a free grain. The sweep's
// result is that of the colour order (colour by colour, ascending pair index within a
// colour), which is a function of the keys alone: deterministic and independent of threads.
//
// It is not run in that order, though. In a large sample every colour is spread over the
// whole of it, so a sweep colour by colour reads every grain's state once per colour from
// memory. A grain's velocities only depend on the impulses at its own contacts, in order;
// any order of the sweep that keeps, at every free grain, the sequence of its contacts of
// the colour order therefore gives the same bits (ContactSchedule, "Regions"). The pairs
// of a region of consecutive grains are swept region by region, all colours of a region
// at once while its grains' states are in the cache, the regions on the threads (a
// barrier per stage of regions, not per colour); then the pairs that fit no region,
// colour by colour (none in a dense Voronoi packing whose grains are numbered row by row). The boundary damping of Eq.
// (5) is handled by the external loads' dissipate() hook.
#include <cstdint>
#include <vector>

#include "polydem/grains.hpp"
#include "polydem/material.hpp"
#include "polydem/pair_list.hpp"
#include "polydem/tail_stealing.hpp"

namespace polydem {

/// Orders derived from the candidate pair list, rebuilt only when the list changes
/// (Verlet rebuilds): the colour order of the damping sweep and the order of the contact
/// forces at each grain (its home segment and late pairs). Both are functions of the keys
/// alone, hence of neither threads nor timing.
class ContactSchedule {
 public:
  /// Rebuilds the orders if the pair keys, the number of grains or the grains' motion
  /// changed since the last call (or a testing hook's region or segment size). The keys are recognised by the list's
  /// revision (every change of them draws a new one), the motion by a copy (1 B per grain): a copy of the keys was 28 B
  /// per grain of a 1 KiB budget (docs/performance.md, "Memory").
  void update(const PairList& pairs, const Grains& g);

  /// The sweep's order (pair indices) and its pieces. A block is at most kBlock pairs of
  /// one colour, block b = order[block_start[b] .. block_end[b]), swept as one (its pairs
  /// share no free grain, eight at a time on vector lanes) unless its colour is
  /// kMaxColours: the remainder, pairs that found no colour below it, swept one by one.
  /// A unit is a run of blocks for one thread, unit u = blocks [unit_block[u],
  /// unit_block[u+1]); a stage is a set of units that share no free grain, stage s =
  /// units [stage_unit[s], stage_unit[s+1]), run on the threads in any order; the stages
  /// run one after another.
  ///
  /// Regions: a pair's predecessors are the pairs before it in the colour order that
  /// share a free grain with it. Walking the colour order, each pair goes to the first
  /// region stage, from that of its latest predecessor on, in whose partition of the
  /// grains its free grains lie in one region. Stages 0 and 2 cut the grains into regions
  /// of region_grains consecutive indices, stage 1 into regions shifted by half of one,
  /// so that a pair across a cut of one stage is inside a region of the next. A region
  /// stage has one unit per region: its pairs in colour order. A pair that fits no
  /// region stage is late: the late pairs follow in colour order, a stage per colour (a
  /// unit per block), then the late remainder as one unit. At every free grain the sweep then keeps the sequence of its
  /// pairs in the colour order: a pair's predecessors come before it in its own unit (the same region, which holds the
  /// shared grain) or in an earlier stage. Hence the same bits as the colour order, with the pairs of a region swept at
  /// once while its grains are in the cache, and a barrier per stage that has pairs (docs/physics.md, "The damping
  /// sweep's order").
  std::vector<std::uint32_t> order;
  std::vector<std::uint32_t> block_start, block_end;
  std::vector<std::uint8_t> block_colour;
  std::vector<std::uint32_t> unit_block;
  std::vector<std::uint32_t> stage_unit;
  /// Grains per region (detail::set_damping_region_grains changes it for tests). A
  /// region's grain states (64 B each) and its pairs' data (~70 B per pair, ~3.5 pairs
  /// per grain) fit a core's L2 cache at 2048; a dense 200 x 200 Voronoi packing has no
  /// late pair then (1024: 2.5 %, 512: 32 %). A constant, not a setting: the energy sums'
  /// blocks depend on it, and a restart must continue them bit for bit. Not a function of
  /// the number of threads either, for the same reason.
  static constexpr std::size_t kRegionGrains = 2048;
  static constexpr unsigned kLateStage = 3;  ///< region stages 0-2, then the late pairs' stages
  std::size_t colours() const { return colours_; }
  std::size_t late_pairs() const { return late_; }  ///< pairs in the late stages
  /// The order of the contact forces at each grain (World's contacts and accumulate
  /// stages). Every grain sums its contacts' forces in key order, whatever the threads.
  /// On threads, the pairs are cut into segments of segment_pairs() consecutive pairs, a
  /// segment run in order by one thread. A grain's home is the segment of its first pair:
  /// its contacts there are a prefix of its key order, added in the contacts stage by the
  /// thread running the home (no other thread writes the grain); the rest, its late pairs,
  /// are added after the stage, in key order. first_pair[i] is grain i's first pair
  /// (kNoPair: none); its late pairs are force_late[force_late_start[i] ..
  /// force_late_start[i+1]), ascending, bit 31 (kSecond) set where i is the pair's second
  /// grain (j). (The force order's late pairs; not the damping sweep's late stages.) In a
  /// dense packing numbered row by row only the grains of a segment's first row have late
  /// pairs (40,000 grains: ~5 % of the contacts).
  std::vector<std::uint32_t> first_pair;
  std::vector<std::uint32_t> force_late;
  std::vector<std::uint32_t> force_late_start;
  static constexpr std::uint32_t kSecond = 0x80000000u;
  static constexpr std::uint32_t kNoPair = 0xffffffffu;
  /// Pairs per segment: a 32nd of the pairs, rounded up to a multiple of the contacts
  /// stage's blocks (kSegmentBlock pairs, which it runs whole), at most kSegmentPairs
  /// (detail::set_force_segment_pairs fixes it for tests). Free as far as the results go
  /// (the sums are in key order for any segments): at least 32 units for the threads' tail
  /// stealing where that is possible; 4096 pairs are ~6 rows of a dense 200 x 200
  /// packing and 35 units at 40,000 grains.
  static constexpr std::size_t kSegmentPairs = 4096;
  static constexpr std::size_t kSegmentBlock = 256;
  std::size_t segment_pairs() const { return segment_pairs_; }
  static constexpr unsigned kMaxColours = 63;  ///< colour 63 is the serial remainder
  static constexpr std::uint32_t kBlock = 128;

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
  std::size_t region_grains_ = 0;  ///< region size of the orders built
  std::size_t segment_pairs_ = 0;  ///< segment size of the force order built
  std::size_t forced_segment_pairs_ = 0;  ///< the testing hook's size it was built with
  std::size_t colours_ = 0, late_ = 0;
};

/// Applies the contact damping impulses to the Gear velocities of `g` for all active
/// pairs, stores each contact's mean viscous force (J/dt) in its history, and returns
/// the kinetic energy removed [J/m]. `schedule` must be up to date for `pairs`
/// (ContactSchedule::update; called here). With `parallel`, the units of each stage run
/// on the OpenMP threads; the result is bit-identical either way.
double damp_contacts(Grains& g, PairList& pairs, const PairTable& table, double dt, ContactSchedule& schedule,
                     bool parallel = false);

namespace detail {
/// Testing hook: with false, damp_contacts sweeps every contact by the scalar code even
/// where the eight-lane AVX-512 sweep could run (both give the same bits; tested).
void set_damping_lanes(bool enabled);
/// Whether damp_contacts uses the eight-lane sweep now (AVX-512F present and allowed).
bool damping_lanes_in_use();
/// Testing hook: the region size of schedules updated from now on (0: the default,
/// ContactSchedule::kRegionGrains). Small regions give every stage pairs in a small
/// sample. Not thread-safe: set it while no step runs.
void set_damping_region_grains(std::size_t grains);
std::size_t damping_region_grains();
/// Testing hook: the segment size of the force order of schedules updated from now on
/// (0: the default, ContactSchedule::segment_pairs; else a multiple of 256, or
/// std::invalid_argument). Small segments give many
/// grains late pairs in a small sample. Not thread-safe: set it while no step runs.
void set_force_segment_pairs(std::size_t pairs);
std::size_t force_segment_pairs();
}  // namespace detail

}  // namespace polydem
