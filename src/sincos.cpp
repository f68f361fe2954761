#include "polydem/sincos.hpp"

#include <bit>
#include <cmath>
#include <cstdint>

namespace polydem {

namespace {

// The polynomial part without the out-of-range case: every lane the same operations.
inline void kernel(double x_signed, double& s, double& c) {
  // On |x|, the sign of x given to the sine at the end: odd and even by construction, and
  // sin(-0) = -0.
  const std::uint64_t sign = std::bit_cast<std::uint64_t>(x_signed) & 0x8000000000000000u;
  const double x = std::bit_cast<double>(std::bit_cast<std::uint64_t>(x_signed) ^ sign);
  constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
  constexpr double kP1 = 0x1.921fb544p+0, kP2 = 0x1.0b4611a6p-34, kP3 = 0x1.3198a2e037073p-69;
  // Round to the nearest integer by adding and subtracting 1.5 * 2^52; the low bits of the
  // biased sum are k modulo 4.
  constexpr double kRound = 0x1.8p52;
  const double biased = x * kTwoOverPi + kRound;
  const double k = biased - kRound;
  const std::uint64_t q = std::bit_cast<std::uint64_t>(biased) & 3u;
  const double r = ((x - k * kP1) - k * kP2) - k * kP3;
  const double w = r * r;
  // sin r = r + r w (-1/3! + w (1/5! - ...)), cos r = 1 + w (-1/2! + w (1/4! - ...)).
  const double ps =
      -0x1.5555555555555p-3 +
      w * (0x1.1111111111111p-7 +
           w * (-0x1.a01a01a01a01ap-13 +
                w * (0x1.71de3a556c734p-19 +
                     w * (-0x1.ae64567f544e4p-26 +
                          w * (0x1.6124613a86d09p-33 + w * (-0x1.ae7f3e733b81fp-41 + w * 0x1.952c77030ad4ap-49))))));
  const double pc =
      -0.5 +
      w * (0x1.5555555555555p-5 +
           w * (-0x1.6c16c16c16c17p-10 +
                w * (0x1.a01a01a01a01ap-16 +
                     w * (-0x1.27e4fb7789f5cp-22 +
                          w * (0x1.1eed8eff8d898p-29 + w * (-0x1.93974a8c07c9dp-37 + w * 0x1.ae7f3e733b81fp-45))))));
  const std::uint64_t sr = std::bit_cast<std::uint64_t>(r + (r * w) * ps);
  const std::uint64_t cr = std::bit_cast<std::uint64_t>(1.0 + w * pc);
  // Quadrant q: sin x = (s, c, -s, -c), cos x = (c, -s, -c, s).
  const std::uint64_t swap = 0u - (q & 1u);
  const std::uint64_t a = (sr & ~swap) | (cr & swap), b = (cr & ~swap) | (sr & swap);
  s = std::bit_cast<double>(a ^ ((q & 2u) << 62) ^ sign);
  c = std::bit_cast<double>(b ^ (((q + 1u) & 2u) << 62));
}

// The loop over a block, compiled once for the x86-64 baseline (two lanes) and once for
// AVX-512 (eight): the same IEEE operations per lane either way, so the same bits.
__attribute__((always_inline)) inline void block(const double* __restrict x, double* __restrict s, double* __restrict c,
                                                 std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) kernel(x[k], s[k], c[k]);
  for (std::size_t k = 0; k < n; ++k)
    if (!(std::fabs(x[k]) <= kSinCosMaxAngle)) sincos(x[k], s[k], c[k]);
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f"))) void block_avx512(const double* x, double* s, double* c, std::size_t n) {
  block(x, s, c, n);
}
const bool g_avx512 = __builtin_cpu_supports("avx512f");
#endif

}  // namespace

void sincos(double x, double& s, double& c) {
  if (std::fabs(x) <= kSinCosMaxAngle) {
    kernel(x, s, c);
  } else {
    s = std::sin(x);
    c = std::cos(x);
  }
}

void sincos_block(const double* x, double* s, double* c, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (g_avx512) return block_avx512(x, s, c, n);
#endif
  block(x, s, c, n);
}

}  // namespace polydem
