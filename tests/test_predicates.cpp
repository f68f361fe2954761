// orient_sign (src/predicates.cpp) against an independent exact evaluation: points on a
// grid of 2^-20 with integer coordinates below 2^40 are exact doubles, and the
// determinant in units of 2^-40 is exact in 128-bit integers. The triples are nearly
// collinear (determinant -2..2 grid units against products of up to ~2^60), so that a
// rounded determinant often has the wrong sign or is 0 (counted: the cases must be hard).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "polydem/predicates.hpp"

#include "test_support.hpp"

namespace polydem {
namespace {

int exact_int_sign(std::int64_t ax, std::int64_t ay, std::int64_t bx, std::int64_t by, std::int64_t cx,
                   std::int64_t cy) {
  const __int128 d = static_cast<__int128>(bx - ax) * (cy - ay) - static_cast<__int128>(by - ay) * (cx - ax);
  return (d > 0) - (d < 0);
}

int rounded_sign(Vec2 a, Vec2 b, Vec2 c) {
  const double d = cross(b - a, c - a);
  return (d > 0.0) - (d < 0.0);
}

// x, y with p x + q y = gcd(p, q) (extended Euclid).
std::int64_t ext_gcd(std::int64_t p, std::int64_t q, std::int64_t& x, std::int64_t& y) {
  if (q == 0) {
    x = 1;
    y = 0;
    return p;
  }
  std::int64_t x1, y1;
  const std::int64_t g = ext_gcd(q, p % q, x1, y1);
  x = y1;
  y = x1 - (p / q) * y1;
  return g;
}

TEST(Predicates, OrientSignIsExactOnNearlyCollinearPoints) {
  test::SplitMix rng(77);
  const double unit = std::ldexp(1.0, -20);
  int rounded_wrong = 0, collinear = 0;
  for (int trial = 0; trial < 100000; ++trial) {
    // a, b = a + (dx, dy) with dx, dy coprime; c = a + j (u, v) + m (dx, dy) with
    // dx v - dy u = 1, so the determinant is exactly j (in grid units squared) while the
    // products in it are ~2^60: rounded, they lose it.
    const std::int64_t ax = static_cast<std::int64_t>(rng.next() % (std::int64_t(1) << 38));
    const std::int64_t ay = static_cast<std::int64_t>(rng.next() % (std::int64_t(1) << 38));
    const int bits = 4 + static_cast<int>(rng.next() % 27);
    std::int64_t dx = 1 + static_cast<std::int64_t>(rng.next() % (std::int64_t(1) << bits));
    std::int64_t dy = 1 + static_cast<std::int64_t>(rng.next() % (std::int64_t(1) << bits));
    if (rng.next() % 2) dx = -dx;
    if (rng.next() % 2) dy = -dy;
    std::int64_t x, y;
    const std::int64_t g = ext_gcd(dx < 0 ? -dx : dx, dy < 0 ? -dy : dy, x, y);
    dx /= g;
    dy /= g;
    ext_gcd(dx < 0 ? -dx : dx, dy < 0 ? -dy : dy, x, y);  // |dx| x + |dy| y = 1
    const std::int64_t v = dx < 0 ? -x : x, u = dy < 0 ? y : -y;  // dx v - dy u = 1
    const std::int64_t j = static_cast<std::int64_t>(rng.next() % 5) - 2;
    const std::int64_t m = static_cast<std::int64_t>(rng.next() % 9) - 4;
    const std::int64_t bx = ax + dx, by = ay + dy;
    const std::int64_t cx = ax + j * u + m * dx, cy = ay + j * v + m * dy;
    const int want = exact_int_sign(ax, ay, bx, by, cx, cy);
    ASSERT_EQ(want, (j > 0) - (j < 0)) << "construction";
    const Vec2 a{ax * unit, ay * unit}, b{bx * unit, by * unit}, c{cx * unit, cy * unit};
    ASSERT_EQ(orient_sign(a, b, c), want) << "trial " << trial;
    // The sign is a property of the triangle: cyclic shifts keep it, a swap flips it.
    ASSERT_EQ(orient_sign(b, c, a), want);
    ASSERT_EQ(orient_sign(c, a, b), want);
    ASSERT_EQ(orient_sign(b, a, c), -want);
    // Scaling by a power of two is exact and keeps the sign.
    const double s = std::ldexp(1.0, static_cast<int>(rng.next() % 200) - 100);
    ASSERT_EQ(orient_sign(a * s, b * s, c * s), want);
    rounded_wrong += rounded_sign(a, b, c) != want;
    collinear += want == 0;
  }
  EXPECT_GT(rounded_wrong, 2000) << "the cases must be hard for rounded arithmetic";
  EXPECT_GT(collinear, 10000);
}

TEST(Predicates, OrientSignOnSimpleTriangles) {
  EXPECT_EQ(orient_sign({0, 0}, {1, 0}, {0, 1}), 1);
  EXPECT_EQ(orient_sign({0, 0}, {0, 1}, {1, 0}), -1);
  EXPECT_EQ(orient_sign({0, 0}, {1, 1}, {2, 2}), 0);
  EXPECT_EQ(orient_sign({1, 1}, {1, 1}, {5, -3}), 0);  // repeated point
  // 0.1, 0.2, 0.3 are not collinear as doubles: 0.1 + 0.2 != 0.3.
  // As doubles 0.1 + 0.2 > 0.3, so (0.3, 0.1 + 0.2) lies above the line y = x: a
  // counter-clockwise turn.
  EXPECT_GT(0.1 + 0.2, 0.3);
  EXPECT_EQ(orient_sign({0.0, 0.0}, {0.1, 0.1}, {0.3, 0.1 + 0.2}), 1);
}

}  // namespace
}  // namespace polydem
