#pragma once
// Gear's corrector (gear.hpp) for a block of grains, in vector lanes.
//
// Why: one grain at a time the compiler forms gear::correct as two-lane operations for a
// grain's x, y state and one-lane ones for its angle: ~25 arithmetic instructions per
// grain. With AVX-512 each state takes three products and three sums in all, and the
// corrector's stage of a 400-grain step took ~16 % less time (docs/performance.md). The
// same operations on the same operands in the same order: gear.hpp's values bit for bit
// (tests/test_block_ops.cpp), where the CPU has AVX-512F and block_ops' lanes are allowed
// (detail::set_block_ops_lanes); elsewhere the template runs.
//
// The predictor stays one grain at a time: written the same way (a grain's derivatives
// r_0..r_3 in one register, lane k adding C(k + m, k) r_{k+m} at its m-th term) it gave
// the same bits and made its stage 2-5 % slower, with loads at every offset or with the
// terms formed by valignq from two registers alike; handing the predicted x, x', phi and
// phi' to the stage's next passes from its registers (whose loads had waited on the
// states' vector stores) brought it to the same speed, within 1.5 %, not below (2026-12-15).
#include <array>
#include <cstddef>
#include <cstdint>

#include "polydem/gear.hpp"
#include "polydem/vec2.hpp"

namespace polydem {

enum class Motion : std::uint8_t;

namespace gear {

/// correct(lin[i], {acc[2i], acc[2i + 1]}, half_dt2) and correct(ang[i], turn[i], half_dt2)
/// for the grains i < n whose motion[i] is Motion::Free (the others are left as they are).
void correct_block(std::array<Vec2, kOrder>* lin, std::array<double, kOrder>* ang, const double* acc,
                   const double* turn, const Motion* motion, std::size_t n, double half_dt2);

}  // namespace gear
}  // namespace polydem
