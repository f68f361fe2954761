// Block divisions and roots (block_ops.hpp) against the scalar IEEE operations, bit for
// bit: division and square root are correctly rounded, so any width must give the value
// of `x / d` and `std::sqrt(x)` one element at a time, here computed by the test itself.
// Every length up to 40 (the vector code's tails), random bit patterns (subnormals,
// zeros of both signs, infinities, NaN), and guards after the block that must not change;
// the vector lanes and the scalar loops (detail::set_block_ops_lanes) alike.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "polydem/block_ops.hpp"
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

TEST(BlockOps, DivisionsAndRootsGiveTheScalarBitsAtEveryLength) {
  // Both paths: the vector lanes where the CPU has them, and the scalar loops.
  for (const bool lanes : {true, false}) {
    detail::set_block_ops_lanes(lanes);
    check_block_ops(lanes);
    detail::set_block_ops_lanes(true);
  }
  if (!detail::block_ops_lanes()) ::testing::Test::RecordProperty("block_ops_lanes", "not on this CPU: scalar only");
}

}  // namespace
}  // namespace polydem
