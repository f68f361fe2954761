#pragma once
// The simulation state and its step. The step is one pipeline of named stages
// (docs/architecture.md):
//   predict -> world vertices -> broadphase -> contacts (narrowphase + law) ->
//   external loads (body force, membrane, ...) -> correct -> damping -> energies.
#include <chrono>
#include <string>
#include <cstdint>
#include <memory>
#include <vector>

#include "polydem/apart_pairs.hpp"
#include "polydem/broadphase.hpp"
#include "polydem/contact_law.hpp"
#include "polydem/damping.hpp"
#include "polydem/energy.hpp"
#include "polydem/grains.hpp"
#include "polydem/material.hpp"
#include "polydem/overlap.hpp"
#include "polydem/pair_list.hpp"
#include "polydem/simulation_error.hpp"
#include "polydem/tail_stealing.hpp"

namespace polydem {

class World;

/// A force acting on grains from outside the packing (the membrane of Eq. 4, a wall, ...).
/// apply() adds to grains.force / grains.torque at the predicted state; the world books
/// its work from the forces it added and the displacement of the step.
class ExternalLoad {
 public:
  virtual ~ExternalLoad() = default;
  virtual void apply(World& world) = 0;
  /// Damping of the load, applied to the Gear velocities after the corrector like the
  /// contact damping (damping.hpp); returns the kinetic energy removed [J/m].
  virtual double dissipate(World& /*world*/) { return 0.0; }
};

/// Wall-clock seconds spent in each stage, summed over steps.
struct StepProfile {
  double predict = 0, broadphase = 0, contacts = 0, accumulate = 0, external = 0, correct = 0, damping = 0;
  std::uint64_t steps = 0;
  /// Pairs the contacts stage left out as proven apart (ApartPairs), summed over the steps.
  std::uint64_t pairs_left_apart = 0;
  /// The overlap kernel's eight-lane passes and the pairs they held (intersect_convex_batch),
  /// summed over the steps: 8 passes - pairs is the number of empty lanes.
  OverlapLaneCounts lanes;
  /// The law's eight-lane passes (law_lanes.hpp), summed over the steps: 0 where the
  /// contacts loop takes the scalar law.
  std::uint64_t law_passes = 0;
};

/// One contact as recorded for outputs (only on steps where recording is asked for).
struct ContactRecord {
  std::uint32_t i = 0, j = 0;
  Overlap overlap;
  ContactResult result;
};

/// One line of World::memory_breakdown.
struct MemoryItem {
  std::string what;
  std::size_t bytes = 0;
};

struct WorldSettings {
  double dt = 0.0;                 ///< time step [s]
  Vec2 gravity;                    ///< body acceleration on every free grain [m/s^2]
  double max_overlap_fraction = 0.25;  ///< guard: dx_n above this x min(radius) stops the run
  std::string contact_law = "coulomb-spring";
  double skin = 0.0;  ///< Verlet skin [m]; 0 chooses 0.1 x the median grain radius
  /// OpenMP regions open only from this many grains on: below it, per-region overhead
  /// makes threads a loss (run one simulation per core instead). Results are identical
  /// either way.
  std::size_t parallel_min_grains = 4000;

  /// max_overlap_fraction's range, (0, 1] (the scene file's): World refuses others, and
  /// the checkpoint reader names the key.
  static bool overlap_fraction_in_range(double f) { return f > 0.0 && f <= 1.0; }
};

class World {
 public:
  World(Grains grains, std::vector<Material> materials, WorldSettings settings);

  /// Restore path (checkpoint.cpp): `grains` already carry their full Gear state, so
  /// neither initialize_accelerations() nor refresh_energies() is called; the caller
  /// restores pairs, broadphase, energies, time and step_count afterwards.
  struct KeepState {};
  World(Grains grains, std::vector<Material> materials, WorldSettings settings, KeepState);

  void step();
  void run(std::uint64_t steps) {
    for (std::uint64_t s = 0; s < steps; ++s) step();
  }

  // State (public: the library is for researchers who drive it from C++).
  Grains grains;
  PairList pairs;
  Broadphase broadphase;
  std::vector<std::unique_ptr<ExternalLoad>> loads;
  Energies energies;
  StepProfile profile;
  double time = 0.0;
  std::uint64_t step_count = 0;

  const WorldSettings& settings() const { return settings_; }
  const std::vector<Material>& materials() const { return materials_; }
  const ContactParams& pair_params(std::size_t i, std::size_t j) const {
    return table_(grains.material[i], grains.material[j]);
  }
  double dt() const { return settings_.dt; }
  /// Largest stable time step estimate for the stiffest contact and lightest grain:
  /// dt_crit = 2 / omega_max with omega_max = sqrt(2 k_n / m_min) (two grains, one contact).
  double critical_time_step() const;

  /// The active contacts of the current state for outputs, without stepping: overlaps
  /// recomputed, forces from the law on a copy of the history (state untouched).
  std::vector<ContactRecord> contact_snapshot() const;
  /// When true, the next step stores every active contact in `records` (for outputs).
  bool record_contacts = false;
  std::vector<ContactRecord> records;

  /// Recomputes the energies stored in the current state (kinetic, elastic) without
  /// stepping; used at start so that the first row of an energy series is meaningful.
  void refresh_energies();
  /// Heap bytes held by the world's containers (capacities), by container group
  /// (src/world_memory.cpp). Loads (the membrane) are not included.
  std::vector<MemoryItem> memory_breakdown() const;
  /// Sets the Gear acceleration terms from the forces at the current state (history and
  /// energy books untouched), so that a run starts without an integrator transient.
  /// Called by the constructor; call again after attaching external loads.
  void initialize_accelerations();
  /// Whether the step's passes open OpenMP regions (from parallel_min_grains grains).
  bool parallel() const { return grains.size() >= settings_.parallel_min_grains; }

 private:
  bool predict();  // returns whether the Verlet list must be rebuilt
  void clear_forces();
  // step_path: the step's own call, whose predictor has measured the grains' motion, so
  // that pairs proven apart may be left out (apart_); false from initialize_accelerations.
  void contacts_stage(bool step_path);
  void accumulate_stage();
  void open_external_books(std::size_t i);
  void add_force_to(std::uint32_t i, Vec2 f, Vec2 c);
  void subtract_force_from(std::uint32_t j, Vec2 f, Vec2 c);
  void external_stage();
  void close_external_books(std::size_t i);
  void correct();
  void dissipate();
  void account_work();
  void add_kinetic(std::size_t i, double& translational, double& rotational) const;

  WorldSettings settings_;
  std::vector<Material> materials_;
  PairTable table_;
  std::unique_ptr<ContactLaw> law_;
  // Per-block partial sums (fixed block size, so sums do not depend on thread count).
  struct BlockSums {
    double en = 0, et = 0, damp = 0, fric = 0;
    std::uint64_t left_apart = 0;
    OverlapLaneCounts lanes;
    std::uint64_t law_passes = 0;
  };
  std::vector<BlockSums> blocks_;
  std::vector<std::uint32_t> bad_overlap_;
  // Whether this step's contacts stage left the late pairs' forces to the accumulate
  // stage (on threads; on one thread it added them all).
  bool late_forces_ = false;
  // The parallel loops' blocks on the threads (tail_stealing.hpp; one loop at a time).
  TailStealing stealing_;
  // Orders derived from the pair list (the damping sweep, the force order).
  ContactSchedule schedule_;
  // Pairs the contacts stage may leave out (apart_pairs.hpp).
  ApartPairs apart_;
  // Work books: the state at the step's start.
  std::vector<Vec2> start_position_;
  std::vector<double> start_angle_;
  // Per-grain storage of the step shared by two phases that never overlap (one buffer
  // instead of two keeps the world under 1 KiB per grain, docs/performance.md, "Memory"):
  // - from predict (or initialize_accelerations) to the contacts stage, each grain's
  //   velocity x'/dt and spin phi'/dt (store_rates), read for each of the grain's ~5.6
  //   contacts instead of dividing again;
  // - from the accumulate stage (open_external_books) to account_work, the external force
  //   and torque of the step (work books).
  struct PerGrainStep {
    std::vector<Vec2> vec;    // velocity, then external force
    std::vector<double> rot;  // spin, then external torque
  } step_;
  /// Grains [i0, i1): step_.vec[i] = x'/dt and step_.rot[i] = phi'/dt (Grains::velocity,
  /// spin), divided in vector lanes (block_ops.hpp: the same bits).
  void store_rates(std::size_t i0, std::size_t i1);
};

}  // namespace polydem
