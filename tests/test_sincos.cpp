// polydem::sincos and sincos_block (sincos.hpp): accuracy against long double, the
// symmetries of sine and cosine bit for bit, the vector block against the scalar function
// bit for bit, and the libm fallback outside the reduced range.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "polydem/grains.hpp"
#include "polydem/rng.hpp"
#include "polydem/sincos.hpp"

namespace polydem {
namespace {

// Size of one unit in the last place of the double nearest to v.
long double ulp_of(long double v) {
  const double a = std::fabs(static_cast<double>(v));
  if (a < std::numeric_limits<double>::min()) return std::numeric_limits<double>::denorm_min();
  return std::nextafter(a, std::numeric_limits<double>::infinity()) - a;
}

struct Worst {
  double ulp = 0.0, abs = 0.0;
  void add(double got, long double want) {
    const long double e = std::fabs(static_cast<long double>(got) - want);
    ulp = std::max(ulp, static_cast<double>(e / ulp_of(want)));
    abs = std::max(abs, static_cast<double>(e));
  }
};

// The error bounds of sincos.hpp: 2 ulp up to |x| = 4 pi, 3 ulp up to kSinCosMaxAngle,
// 2^-52 absolute everywhere. The reference is the x87 long double sine (64-bit mantissa,
// 2^-11 ulp of a double), an implementation independent of the code under test.
void check_range(double lo, double hi, double ulp_bound, int samples, std::uint64_t seed) {
  Rng rng(seed);
  Worst s, c;
  for (int k = 0; k < samples; ++k) {
    const double x = rng.uniform(lo, hi);
    double sx, cx;
    sincos(x, sx, cx);
    s.add(sx, sinl(static_cast<long double>(x)));
    c.add(cx, cosl(static_cast<long double>(x)));
  }
  EXPECT_LE(s.ulp, ulp_bound) << "sine on [" << lo << ", " << hi << "]";
  EXPECT_LE(c.ulp, ulp_bound) << "cosine on [" << lo << ", " << hi << "]";
  EXPECT_LE(s.abs, 0x1p-52);
  EXPECT_LE(c.abs, 0x1p-52);
}

TEST(SinCos, AccurateAgainstLongDouble) {
  check_range(-4.0 * std::numbers::pi, 4.0 * std::numbers::pi, 2.0, 400000, 11);
  check_range(-1e-3, 1e-3, 2.0, 100000, 12);  // grains in a quasi-static packing
  check_range(-kSinCosMaxAngle, kSinCosMaxAngle, 3.0, 400000, 13);
}

TEST(SinCos, AccurateNearMultiplesOfHalfPi) {
  // Where the reduction cancels most: the doubles next to k pi/2 (sine or cosine near 0,
  // where a relative error shows at once), k up to the end of the range.
  Worst s, c;
  for (long k = -600000; k <= 600000; k += 997) {
    const double x0 = static_cast<double>(static_cast<long double>(k) * std::numbers::pi_v<long double> / 2);
    double x = x0;
    for (int d = 0; d < 4; ++d, x = std::nextafter(x, 1e300)) {
      double sx, cx;
      sincos(x, sx, cx);
      s.add(sx, sinl(static_cast<long double>(x)));
      c.add(cx, cosl(static_cast<long double>(x)));
    }
  }
  // The doubles in range nearest to a multiple of pi/2 (found by an exhaustive search over
  // k against quad precision): |r| = 2^-60.5 and 2^-54.3.
  for (double x : {45.553093477052002, 321307.9594422229}) {
    double sx, cx;
    sincos(x, sx, cx);
    s.add(sx, sinl(static_cast<long double>(x)));
    c.add(cx, cosl(static_cast<long double>(x)));
  }
  EXPECT_LE(s.ulp, 3.0);
  EXPECT_LE(c.ulp, 3.0);
}

TEST(SinCos, ExactValuesAndSymmetriesBitForBit) {
  double s, c;
  sincos(0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_FALSE(std::signbit(s));
  EXPECT_EQ(c, 1.0);
  sincos(-0.0, s, c);
  EXPECT_TRUE(std::signbit(s)) << "sin(-0) = -0";
  EXPECT_EQ(c, 1.0);
  // sin x = x and cos x = 1 in double precision for |x| < 2^-27.
  sincos(0x1p-30, s, c);
  EXPECT_EQ(s, 0x1p-30);
  EXPECT_EQ(c, 1.0);
  Rng rng(5);
  for (int k = 0; k < 20000; ++k) {
    const double x = rng.uniform(-100.0, 100.0);
    double sp, cp, sm, cm;
    sincos(x, sp, cp);
    sincos(-x, sm, cm);
    ASSERT_EQ(sm, -sp) << "sine is odd at x = " << x;
    ASSERT_EQ(cm, cp) << "cosine is even at x = " << x;
    ASSERT_LE(std::fabs(sp), 1.0);
    ASSERT_LE(std::fabs(cp), 1.0);
  }
}

TEST(SinCos, BlockGivesTheBitsOfTheScalarFunction) {
  // Lengths around the vector widths, and inputs outside the reduced range among them.
  Rng rng(7);
  for (std::size_t n : {1u, 2u, 7u, 8u, 9u, 63u, 64u, 65u}) {
    std::vector<double> x(n), s(n), c(n);
    for (std::size_t k = 0; k < n; ++k) x[k] = rng.uniform(-50.0, 50.0);
    if (n > 3) {
      x[1] = 3.0e7;  // beyond kSinCosMaxAngle: libm
      x[2] = std::numeric_limits<double>::quiet_NaN();
      x[3] = -std::numeric_limits<double>::infinity();
    }
    sincos_block(x.data(), s.data(), c.data(), n);
    for (std::size_t k = 0; k < n; ++k) {
      double sk, ck;
      sincos(x[k], sk, ck);
      if (std::isnan(sk)) {
        EXPECT_TRUE(std::isnan(s[k]) && std::isnan(c[k])) << "n " << n << " k " << k;
        continue;
      }
      EXPECT_EQ(std::bit_cast<std::uint64_t>(s[k]), std::bit_cast<std::uint64_t>(sk)) << "n " << n << " k " << k;
      EXPECT_EQ(std::bit_cast<std::uint64_t>(c[k]), std::bit_cast<std::uint64_t>(ck)) << "n " << n << " k " << k;
    }
  }
}

TEST(SinCos, BeyondTheRangeIsLibm) {
  for (double x : {1.0e6 + 1.0, -2.5e7, 1.0e300}) {
    double s, c;
    sincos(x, s, c);
    EXPECT_EQ(s, std::sin(x));
    EXPECT_EQ(c, std::cos(x));
  }
  double s, c;
  sincos(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c)) << "a NaN angle must stay visible to the guards";
}

TEST(SinCos, WorldVerticesAreTheRotatedBody) {
  // update_world(i) and update_world(i, c, s) with the block's values agree bit for bit,
  // and the vertices are the body's turned by the angle (closed form: a unit square's
  // corner at 45 degrees lies on an axis).
  Grains g;
  const std::vector<Vec2> square{{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
  g.add(square, 1.0, 0, Motion::Free, {}, 0.0, 1e-3);
  g.ang[0][0] = std::numbers::pi / 4;
  g.update_world(0);
  const std::vector<Vec2> scalar(g.world(0).begin(), g.world(0).end());
  double s, c;
  const double phi = g.angle(0);
  sincos_block(&phi, &s, &c, 1);
  g.update_world(0, c, s);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(g.world(0)[k].x, scalar[k].x);
    EXPECT_EQ(g.world(0)[k].y, scalar[k].y);
  }
  const double h = std::sqrt(0.5);
  EXPECT_NEAR(g.world(0)[0].x, 0.0, 1e-15);
  EXPECT_NEAR(g.world(0)[0].y, -h, 1e-15);
  EXPECT_NEAR(g.world(0)[1].x, h, 1e-15);
  EXPECT_NEAR(g.world(0)[1].y, 0.0, 1e-15);
}

}  // namespace
}  // namespace polydem
