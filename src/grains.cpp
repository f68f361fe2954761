#include "polydem/grains.hpp"

#include <cmath>

#include "polydem/block_ops.hpp"
#include "polydem/polygon.hpp"
#include "polydem/sincos.hpp"

namespace polydem {

std::uint32_t Grains::add(std::span<const Vec2> poly, double density, std::uint16_t material_id, Motion m,
                          Vec2 velocity, double spin, double dt) {
  const Vec2 c = polygon_centroid(poly);
  const double a = polygon_area(poly);
  for (const Vec2& v : poly) body_vertices.push_back(v - c);
  world_vertices.insert(world_vertices.end(), poly.begin(), poly.end());
  vert_offset.push_back(static_cast<std::uint32_t>(body_vertices.size()));
  area.push_back(a);
  mass.push_back(density * a);
  inertia.push_back(density * polygon_polar_moment(poly));
  radius.push_back(polygon_radius(poly, c));
  material.push_back(material_id);
  motion.push_back(m);
  if (m == Motion::Fixed) {
    velocity = {};
    spin = 0.0;
  }
  lin.push_back(gear::init(c, velocity, Vec2{}, dt));
  ang.push_back(gear::init(0.0, spin, 0.0, dt));
  force.emplace_back();
  torque.push_back(0.0);
  return static_cast<std::uint32_t>(mass.size() - 1);
}

void Grains::update_world(std::size_t i) {
  double s, c;
  sincos(ang[i][0], s, c);
  update_world(i, c, s);
}

void Grains::update_world(std::size_t i, double c, double s) {
  const Vec2 x = lin[i][0];
  for (std::uint32_t k = vert_offset[i]; k < vert_offset[i + 1]; ++k)
    world_vertices[k] = x + rotate(body_vertices[k], c, s);
}

void Grains::update_world_block(std::size_t i0, std::size_t i1, const double* c, const double* s) {
  if (i1 <= i0) return;
  // The positions x_i are lin[i][0]: every sizeof(lin[0]) / sizeof(double) doubles.
  static_assert(sizeof(lin[0]) == gear::kOrder * sizeof(Vec2) && sizeof(Vec2) == 2 * sizeof(double));
  place_vertices_block(body_vertices.data(), world_vertices.data(), vert_offset.data() + i0, &lin[i0][0].x,
                       sizeof(lin[0]) / sizeof(double), c, s, i1 - i0);
}

void Grains::update_world_all(bool parallel) {
  (void)parallel;  // read by the OpenMP pragma only
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(size());
#pragma omp parallel for schedule(static) if (parallel)
  for (std::ptrdiff_t i = 0; i < n; ++i) update_world(static_cast<std::size_t>(i));
}

void Grains::rescale_time_step(double dt_old, double dt_new) {
  const double r = dt_new / dt_old;
  for (std::size_t i = 0; i < size(); ++i) {
    double f = 1.0;
    for (int k = 0; k < gear::kOrder; ++k) {
      lin[i][k] *= f;
      ang[i][k] *= f;
      f *= r;
    }
  }
}

void Grains::reserve(std::size_t n, std::size_t vertices) {
  const std::size_t g = size() + n, v = body_vertices.size() + vertices;
  vert_offset.reserve(g + 1);
  body_vertices.reserve(v);
  world_vertices.reserve(v);
  for (auto* a : {&area, &mass, &inertia, &radius, &torque}) a->reserve(g);
  material.reserve(g);
  motion.reserve(g);
  lin.reserve(g);
  ang.reserve(g);
  force.reserve(g);
}

void Grains::shrink_to_fit() {
  vert_offset.shrink_to_fit();
  body_vertices.shrink_to_fit();
  world_vertices.shrink_to_fit();
  area.shrink_to_fit();
  mass.shrink_to_fit();
  inertia.shrink_to_fit();
  radius.shrink_to_fit();
  material.shrink_to_fit();
  motion.shrink_to_fit();
  lin.shrink_to_fit();
  ang.shrink_to_fit();
  force.shrink_to_fit();
  torque.shrink_to_fit();
}

}  // namespace polydem
