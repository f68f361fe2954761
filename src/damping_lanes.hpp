#pragma once
// Eight contacts of one colour per AVX-512 pass for the damping sweep (damping.cpp;
// docs/performance.md, "The damping's passes and the per-grain divisions").
#include <cstdint>

#include "polydem/contact_law.hpp"
#include "polydem/damping.hpp"
#include "polydem/vec2.hpp"

namespace polydem::damping_lanes {

/// True when sweep8 runs on this CPU (AVX-512F) and detail::set_damping_lanes allows it.
bool available();

/// The impulses of `count` (1..8) contacts p[l] between grains i[l] and j[l] with damping
/// rates gamma_n[l], gamma_t[l]: what damp_contacts' per-contact code gives taking them
/// one after the other, bit for bit (the same IEEE operations in every lane; `removed`
/// is accumulated in contact order). The contacts must touch distinct free grains (one
/// colour); grains that are not free may repeat (they are read, never written).
void sweep8(ContactSchedule::GrainState* gs, const std::uint32_t* p, const std::uint32_t* i, const std::uint32_t* j,
            const double* gamma_n, const double* gamma_t, const Vec2* point, const Vec2* normal,
            ContactHistory* history, int count, double dt, double inv_dt, double& removed);

}  // namespace polydem::damping_lanes
