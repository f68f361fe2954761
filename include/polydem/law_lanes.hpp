#pragma once
// The paper's contact law (CoulombSpringLaw, Eqs. 1-3) for eight contacts per AVX-512
// pass, in the contacts stage (World::contacts_stage; docs/performance.md, "The law in
// vector lanes"). Lane l runs contact l with the scalar law's IEEE operations, in its
// order (no FMA: -ffp-contract=off), so each lane has the scalar code's bits.
#include <cstddef>
#include <cstdint>

#include <array>

#include "polydem/contact_law.hpp"
#include "polydem/gear.hpp"
#include "polydem/material.hpp"
#include "polydem/overlap.hpp"
#include "polydem/vec2.hpp"

namespace polydem::law_lanes {

/// Contacts per pass.
inline constexpr std::size_t kWidth = 8;

/// True when the lanes run on this CPU (AVX-512F) and detail::set_law_lanes allows them.
bool available();

/// What the contacts of one chunk read: slot q is pair pair[q] of grains first[q] and
/// second[q], with the overlap overlap[q], taken where hit[q]. The last pass reads whole
/// rows: the three index arrays must hold valid indices, and `overlap` readable memory,
/// up to the next multiple of 8 slots.
struct Chunk {
  using GearRow = std::array<Vec2, gear::kOrder>;
  const Overlap* overlap;
  const bool* hit;
  const std::uint32_t* pair;
  const std::uint32_t* first;
  const std::uint32_t* second;
  const GearRow* lin;    // each grain's Gear state (x is its row 0)
  const Vec2* velocity;  // x'/dt of the predicted state
  const double* spin;    // phi'/dt
  const ContactHistory* history;
  const std::uint16_t* material;
  PairTable::View params;
  double dt;
};

/// The law's results for each slot that hit: the force on i (on j its opposite), the
/// torques about each grain's centre cross(c - x, f), the tangential spring's new dx_t,
/// the three energies of ContactResult, and whether it slides (bit q % kWidth of
/// sliding[q / kWidth]). Rows have room for whole passes.
struct Results {
  static constexpr std::size_t kCapacity = 128;
  double fx[kCapacity], fy[kCapacity], torque_i[kCapacity], torque_j[kCapacity], dx_t[kCapacity];
  double energy_normal[kCapacity], energy_tangential[kCapacity], friction_loss[kCapacity];
  std::uint8_t sliding[kCapacity / kWidth];
  static_assert(kCapacity % kWidth == 0 && kWidth == 8);  // (a pass's mask is a byte)
};

/// Slots [0, n) of the chunk, n <= Results::kCapacity; needs available(). For each slot
/// that hits, the bits of World::contacts_stage's Eq. (3) and CoulombSpringLaw::compute;
/// the other slots' results are unspecified.
void coulomb_spring(const Chunk& c, std::size_t n, Results& out);

}  // namespace polydem::law_lanes

namespace polydem::detail {
/// Testing hook: with false, the contacts stage takes the scalar law (the same bits:
/// tested). Not thread-safe: call only while no step runs.
void set_law_lanes(bool enabled);
}  // namespace polydem::detail
