#pragma once
// The grains: rigid convex polygons, stored as structure-of-arrays so that the step's
// loops stream through memory (docs/architecture.md, "Data layout"). A grain's index is
// its id: grains are never added or removed during a run, so ids are stable keys.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "polydem/gear.hpp"
#include "polydem/vec2.hpp"

namespace polydem {

enum class Motion : std::uint8_t {
  Free = 0,        ///< integrated from the forces
  Fixed = 1,       ///< never moves
  Prescribed = 2,  ///< moves with a constant velocity and spin, whatever the forces
};

struct Grains {
  // Shape, in the body frame: vertices relative to the centre of mass, at phi = 0.
  std::vector<std::uint32_t> vert_offset{0};  ///< size n+1: vertices of i are [off[i], off[i+1])
  std::vector<Vec2> body_vertices;
  std::vector<Vec2> world_vertices;  ///< refreshed after every predictor (same layout)

  std::vector<double> area;     ///< [m^2]
  std::vector<double> mass;     ///< per unit thickness [kg/m]
  std::vector<double> inertia;  ///< per unit thickness [kg m]
  std::vector<double> radius;   ///< largest centre-vertex distance [m]
  std::vector<std::uint16_t> material;
  std::vector<Motion> motion;

  // Gear state (gear.hpp): scaled derivatives of position and orientation.
  std::vector<std::array<Vec2, gear::kOrder>> lin;
  std::vector<std::array<double, gear::kOrder>> ang;

  // Forces and torques of the current step (on the predicted state).
  std::vector<Vec2> force;
  std::vector<double> torque;

  std::size_t size() const { return mass.size(); }
  std::span<const Vec2> world(std::size_t i) const {
    return {world_vertices.data() + vert_offset[i], vert_offset[i + 1] - vert_offset[i]};
  }
  std::span<const Vec2> body(std::size_t i) const {
    return {body_vertices.data() + vert_offset[i], vert_offset[i + 1] - vert_offset[i]};
  }
  Vec2 position(std::size_t i) const { return lin[i][0]; }
  double angle(std::size_t i) const { return ang[i][0]; }
  /// Velocity and spin need the time step because the Gear state is scaled by it.
  Vec2 velocity(std::size_t i, double dt) const { return lin[i][1] / dt; }
  double spin(std::size_t i, double dt) const { return ang[i][1] / dt; }

  /// Appends a grain from its world vertices (convex, counter-clockwise). The centre of
  /// mass is the polygon centroid; returns the new grain's index.
  std::uint32_t add(std::span<const Vec2> world_polygon, double density, std::uint16_t material_id,
                    Motion m, Vec2 velocity, double spin, double dt);
  /// Recomputes world_vertices of grain i from its position and orientation (the
  /// rotation by polydem::sincos, sincos.hpp).
  void update_world(std::size_t i);
  /// The same with c = cos and s = sin of the grain's angle already at hand (sincos or
  /// sincos_block of angle(i)): the same bits as update_world(i).
  void update_world(std::size_t i, double c, double s);
  /// update_world(i, c[i - i0], s[i - i0]) for the grains i in [i0, i1), four vertices per
  /// vector pass (place_vertices_block): the same bits.
  void update_world_block(std::size_t i0, std::size_t i1, const double* c, const double* s);
  void update_world_all(bool parallel = false);
  /// Room for `grains` more grains with `vertices` more vertices in all, so that adding
  /// them leaves no spare capacity (and no copies on the way).
  void reserve(std::size_t grains, std::size_t vertices);
  /// Drops the spare capacity that adding grain by grain leaves (up to 2x per array:
  /// ~155 B per grain at 40,000 grains, docs/performance.md "Memory").
  void shrink_to_fit();
  /// Rescales the Gear derivatives when the time step changes from dt_old to dt_new.
  void rescale_time_step(double dt_old, double dt_new);
};

}  // namespace polydem
