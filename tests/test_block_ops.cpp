// Block divisions and roots (block_ops.hpp) against the scalar IEEE operations, bit for
// bit: division and square root are correctly rounded, so any width must give the value
// of `x / d` and `std::sqrt(x)` one element at a time, here computed by the test itself.
// Every length up to 40 (the vector code's tails), random bit patterns (subnormals,
// zeros of both signs, infinities, NaN), and guards after the block that must not change;
// the vector lanes and the scalar loops (detail::set_block_ops_lanes) alike.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "polydem/block_ops.hpp"
#include "polydem/gear_lanes.hpp"
#include "polydem/grains.hpp"
#include "polydem/rng.hpp"

namespace polydem {
namespace {

constexpr double kGuard = -12345.678;
constexpr std::size_t kGuards = 9;

// A double from a random bit pattern, or one of the special values now and then.
double any_double(Rng& rng) {
  const std::uint64_t r = rng.next();
  switch (r % 16) {
    case 0:
      return 0.0;
    case 1:
      return -0.0;
    case 2:
      return std::numeric_limits<double>::infinity();
    case 3:
      return std::numeric_limits<double>::denorm_min() * static_cast<double>(r >> 40);
    case 4:
      return std::numeric_limits<double>::quiet_NaN();
    case 5:
      return std::numeric_limits<double>::max();
    default:
      return std::bit_cast<double>(r);
  }
}

std::vector<double> randoms(Rng& rng, std::size_t n) {
  std::vector<double> v(n + kGuards, kGuard);
  for (std::size_t k = 0; k < n; ++k) v[k] = any_double(rng);
  return v;
}

// Equal bits, NaN results included (x86 forms them by the same rules at every width).
bool same(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

// Equal bits, or NaN for NaN: a NaN result may carry either operand's payload where the
// compiler may swap the operands of a scalar product or sum.
bool agree(double a, double b) { return same(a, b) || (std::isnan(a) && std::isnan(b)); }

void expect_guards(const std::vector<double>& v, std::size_t n, const char* what) {
  for (std::size_t k = n; k < v.size(); ++k) ASSERT_EQ(v[k], kGuard) << what << ": element " << k << " past " << n;
}

void check_block_ops(bool lanes) {
  SCOPED_TRACE(lanes ? "lanes" : "scalar loops");
  Rng rng(20261215);
  for (int round = 0; round < 20; ++round) {
    for (std::size_t n = 0; n <= 40; ++n) {
      const double d = any_double(rng);
      {
        std::vector<double> x = randoms(rng, n);
        const std::vector<double> x0 = x;
        divide_block(x.data(), n, d);
        for (std::size_t k = 0; k < n; ++k) ASSERT_TRUE(same(x[k], x0[k] / d)) << "divide n " << n << " k " << k;
        expect_guards(x, n, "divide");
      }
      {
        const std::vector<double> num = randoms(rng, 2 * n), den = randoms(rng, n);
        std::vector<double> out(2 * n + kGuards, kGuard);
        divide_pairs_block(num.data(), den.data(), out.data(), n);
        for (std::size_t k = 0; k < 2 * n; ++k)
          ASSERT_TRUE(same(out[k], num[k] / den[k / 2])) << "pairs n " << n << " k " << k;
        expect_guards(out, 2 * n, "pairs");
        std::vector<double> in_place = num;  // out may be num
        divide_pairs_block(in_place.data(), den.data(), in_place.data(), n);
        for (std::size_t k = 0; k < 2 * n; ++k) ASSERT_TRUE(same(in_place[k], out[k])) << "pairs in place " << k;
      }
      {
        const std::vector<double> num = randoms(rng, n), den = randoms(rng, n);
        std::vector<double> out(n + kGuards, kGuard);
        divide_each_block(num.data(), den.data(), out.data(), n);
        for (std::size_t k = 0; k < n; ++k) ASSERT_TRUE(same(out[k], num[k] / den[k])) << "each n " << n << " k " << k;
        expect_guards(out, n, "each");
      }
      {
        // States of 5 doubles, their vectors at 1 and 2 (pairs) and their doubles at 3.
        constexpr std::size_t kStride = 5;
        const std::vector<double> src = randoms(rng, kStride * n + 4);
        std::vector<double> out(2 * n + kGuards, kGuard);
        divide_strided_pairs_block(src.data() + 1, kStride, d, out.data(), n);
        for (std::size_t k = 0; k < 2 * n; ++k)
          ASSERT_TRUE(same(out[k], src[1 + (k / 2) * kStride + k % 2] / d)) << "strided pairs n " << n << " k " << k;
        expect_guards(out, 2 * n, "strided pairs");
        std::vector<double> one(n + kGuards, kGuard);
        divide_strided_block(src.data() + 3, kStride, d, one.data(), n);
        for (std::size_t k = 0; k < n; ++k)
          ASSERT_TRUE(same(one[k], src[3 + k * kStride] / d)) << "strided n " << n << " k " << k;
        expect_guards(one, n, "strided");
      }
      {
        std::vector<double> x = randoms(rng, n);
        for (std::size_t k = 0; k < n; ++k) x[k] = std::fabs(x[k]);  // the callers' sums of squares
        const std::vector<double> x0 = x;
        sqrt_block(x.data(), n);
        for (std::size_t k = 0; k < n; ++k) ASSERT_TRUE(same(x[k], std::sqrt(x0[k]))) << "sqrt n " << n << " k " << k;
        expect_guards(x, n, "sqrt");
      }
    }
  }
}

// check(lanes) on both paths: the vector lanes where the CPU has them, and the scalar loops.
void on_both_paths(void (*check)(bool)) {
  for (const bool lanes : {true, false}) {
    detail::set_block_ops_lanes(lanes);
    check(lanes);
    detail::set_block_ops_lanes(true);
  }
  if (!detail::block_ops_lanes()) ::testing::Test::RecordProperty("block_ops_lanes", "not on this CPU: scalar only");
}

TEST(BlockOps, DivisionsAndRootsGiveTheScalarBitsAtEveryLength) { on_both_paths(check_block_ops); }

// World vertices of a block of grains against p + rotate(b, c, s) vertex by vertex (vec2.hpp):
// grains of 0 to 13 vertices (the vector passes' tails, and more than two passes), random
// bit patterns, positions at a stride, and guard vertices before and after the block's.
// A NaN result may carry either operand's payload, as the compiler may swap the operands
// of a scalar product or sum, so NaN matches NaN.
void check_place_vertices(bool lanes) {
  SCOPED_TRACE(lanes ? "lanes" : "scalar loops");
  Rng rng(20261216);
  constexpr std::uint32_t kBefore = 3;
  constexpr std::size_t kStride = 5;  // doubles from one grain's position to the next
  for (int round = 0; round < 40; ++round) {
    for (std::size_t n = 0; n <= 12; ++n) {
      std::vector<std::uint32_t> off{kBefore};
      for (std::size_t g = 0; g < n; ++g) off.push_back(off.back() + static_cast<std::uint32_t>(rng.next() % 14));
      const std::size_t nv = off.back() + kGuards;
      std::vector<Vec2> body(nv), world(nv, Vec2{kGuard, kGuard});
      for (Vec2& b : body) b = {any_double(rng), any_double(rng)};
      const std::vector<double> pos = randoms(rng, kStride * n), c = randoms(rng, n), sn = randoms(rng, n);
      place_vertices_block(body.data(), world.data(), off.data(), pos.data(), kStride, c.data(), sn.data(), n);
      for (std::uint32_t k = 0; k < kBefore; ++k) ASSERT_TRUE(world[k] == Vec2(kGuard, kGuard)) << "before " << k;
      for (std::size_t g = 0; g < n; ++g)
        for (std::uint32_t k = off[g]; k < off[g + 1]; ++k) {
          const Vec2 want = Vec2{pos[g * kStride], pos[g * kStride + 1]} + rotate(body[k], c[g], sn[g]);
          ASSERT_TRUE(agree(world[k].x, want.x) && agree(world[k].y, want.y))
              << "n " << n << " grain " << g << " vertex " << k - off[g] << " of " << off[g + 1] - off[g];
        }
      for (std::size_t k = off.back(); k < nv; ++k) ASSERT_TRUE(world[k] == Vec2(kGuard, kGuard)) << "after " << k;
    }
  }
}

TEST(BlockOps, WorldVerticesGiveTheScalarBits) { on_both_paths(check_place_vertices); }

// Gear's corrector for a block of grains against gear::correct grain by grain (gear.hpp):
// random bit patterns for the states, the accelerations and the step, every motion (only
// free grains change), blocks of 0 to 20 grains and guard grains after them.
void check_correct_block(bool lanes) {
  SCOPED_TRACE(lanes ? "lanes" : "scalar loops");
  Rng rng(20261217);
  using Lin = std::array<Vec2, gear::kOrder>;
  using Ang = std::array<double, gear::kOrder>;
  for (int round = 0; round < 40; ++round) {
    for (std::size_t n = 0; n <= 20; ++n) {
      const std::size_t all = n + 2;  // two guard grains
      std::vector<Lin> lin(all);
      std::vector<Ang> ang(all);
      for (std::size_t i = 0; i < all; ++i)
        for (int k = 0; k < gear::kOrder; ++k) {
          lin[i][k] = {any_double(rng), any_double(rng)};
          ang[i][k] = any_double(rng);
        }
      std::vector<Motion> motion(all);
      for (Motion& m : motion) m = static_cast<Motion>(rng.next() % 3);
      const std::vector<double> acc = randoms(rng, 2 * all), turn = randoms(rng, all);
      const double h = any_double(rng);
      std::vector<Lin> want_lin = lin;
      std::vector<Ang> want_ang = ang;
      for (std::size_t i = 0; i < n; ++i) {
        if (motion[i] != Motion::Free) continue;
        gear::correct(want_lin[i], Vec2{acc[2 * i], acc[2 * i + 1]}, h);
        gear::correct(want_ang[i], turn[i], h);
      }
      gear::correct_block(lin.data(), ang.data(), acc.data(), turn.data(), motion.data(), n, h);
      for (std::size_t i = 0; i < all; ++i)
        for (int k = 0; k < gear::kOrder; ++k)
          ASSERT_TRUE(agree(lin[i][k].x, want_lin[i][k].x) && agree(lin[i][k].y, want_lin[i][k].y) &&
                      agree(ang[i][k], want_ang[i][k]))
              << "n " << n << " grain " << i << " derivative " << k << " motion " << static_cast<int>(motion[i]);
    }
  }
}

TEST(BlockOps, GearCorrectorGivesTheTemplatesBits) { on_both_paths(check_correct_block); }

}  // namespace
}  // namespace polydem
