#pragma once
// Divisions, square roots and rotations of the per-grain passes over a block of grains at once.
//
// Why: the predictor and the corrector divide each grain's rates and forces (x'/dt,
// phi'/dt, f/m, T/I: six divisions per grain, four instructions as scalar or two-lane
// ones) and take a root for the Verlet check. One grain at a time these wait for the
// core's divider; over a block they fill vector lanes (eight on AVX-512). Division and square
// root are correctly rounded by IEEE 754 at every width, so the values are the ones a
// grain-by-grain loop gives, bit for bit (tests/test_block_ops.cpp).
#include <cstddef>
#include <cstdint>

#include "polydem/vec2.hpp"

namespace polydem {

/// x[k] = x[k] / d for k < n.
void divide_block(double* x, std::size_t n, double d);

/// out[2k + c] = num[2k + c] / den[k] for k < n, c = 0, 1: the components of n vectors
/// (x, y interleaved, as Vec2 arrays are) over one scalar each. out may be num.
void divide_pairs_block(const double* num, const double* den, double* out, std::size_t n);

/// out[k] = num[k] / den[k] for k < n. out may be num.
void divide_each_block(const double* num, const double* den, double* out, std::size_t n);

/// out[2k + c] = src[k stride + c] / d for k < n, c = 0, 1: n vectors read at a stride of
/// `stride` doubles (a Vec2 field of an array of states), over one scalar, into out.
/// out[k] = src[k stride] / d the same for one double per state (divide_strided_block).
/// The vector lanes are filled by loads of the states' own width: a wide load of values just
/// stored one state at a time waits for those stores to reach the cache.
void divide_strided_pairs_block(const double* src, std::size_t stride, double d, double* out, std::size_t n);
void divide_strided_block(const double* src, std::size_t stride, double d, double* out, std::size_t n);

/// x[k] = sqrt(x[k]) for k < n (as std::sqrt gives; no errno for x < 0, which the callers
/// do not pass: sums of squares).
void sqrt_block(double* x, std::size_t n);

/// world[k] = p_g + rotate(body[k], c[g], s[g]) for the vertices k in [off[g], off[g + 1])
/// of the grains g < n, with p_g = (pos[g * stride], pos[g * stride + 1]): the world
/// vertices of a block of grains (Grains::update_world) whose cosines and sines are at
/// hand. The operations of vec2.hpp's rotate and Vec2's sum on the same operands in the
/// same order, four vertices per vector pass: the same bits as vertex by vertex.
void place_vertices_block(const Vec2* body, Vec2* world, const std::uint32_t* off, const double* pos,
                          std::size_t stride, const double* c, const double* s, std::size_t n);

namespace detail {
/// Testing hook: with false, the functions above take their scalar loops (the same bits:
/// tested). Not thread-safe: call only while no step runs.
void set_block_ops_lanes(bool enabled);
/// Whether they use vector lanes (AVX-512F on this CPU, and the hook allows it).
bool block_ops_lanes();
}  // namespace detail

}  // namespace polydem
