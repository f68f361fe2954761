// World::memory_breakdown: the heap bytes a world holds, container by container
// (capacity, not size: what the process actually keeps). The benchmark
// (bench/step_profile.cpp) prints it beside VmRSS and VmHWM, so that a regression names
// its container (docs/performance.md, "Memory").
#include "polydem/world.hpp"

namespace polydem {

namespace {

template <class T>
std::size_t bytes(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

}  // namespace

std::vector<MemoryItem> World::memory_breakdown() const {
  const Grains& g = grains;
  const ContactSchedule& s = schedule_;
  return {
      {"grains.vertices (body + world + offsets)",
       bytes(g.body_vertices) + bytes(g.world_vertices) + bytes(g.vert_offset)},
      {"grains.properties (area, mass, inertia, radius, material, motion)",
       bytes(g.area) + bytes(g.mass) + bytes(g.inertia) + bytes(g.radius) + bytes(g.material) + bytes(g.motion)},
      {"grains.gear (lin + ang)", bytes(g.lin) + bytes(g.ang)},
      {"grains.forces", bytes(g.force) + bytes(g.torque)},
      {"pairs.keys + active + hint", bytes(pairs.keys()) + bytes(pairs.active) + bytes(pairs.hint)},
      {"pairs.history", bytes(pairs.history)},
      {"pairs.force + point + normal", bytes(pairs.force) + bytes(pairs.point) + bytes(pairs.normal)},
      {"broadphase (reference positions)", bytes(broadphase.ref_position) + bytes(broadphase.ref_angle)},
      {"schedule (sweep order, blocks, force order)",
       bytes(s.order) + bytes(s.block_start) + bytes(s.block_end) + bytes(s.block_colour) + bytes(s.unit_block) +
           bytes(s.stage_unit) + bytes(s.first_pair) + bytes(s.force_late) + bytes(s.force_late_start) +
           bytes(s.block_sum) + s.change_detector_bytes()},
      {"schedule.grain_state (damping sweep)", bytes(s.grain_state)},
      {"pairs proven apart (motions, slacks)", apart_.memory_bytes()},
      {"work books (and the step's rates)",
       bytes(step_.vec) + bytes(start_position_) + bytes(step_.rot) + bytes(start_angle_)},
      {"block sums, guards, records", bytes(blocks_) + bytes(bad_overlap_) + bytes(records)},
  };
}

}  // namespace polydem
