#pragma once
// Sine and cosine of the grains' rotation angles, for the world vertices of every step
// (Grains::update_world: x_i + R(phi_i) r_k, model.md §1). Written out here instead of
// calling libm for two reasons:
// - speed: libm's sincos is one call per grain with its own latency chain (~4 % of the
//   400-grain step); this code has no branch, so a loop over a block of grains runs in
//   vector lanes (sincos_block);
// - the bits: libm's results may differ between its versions and between its FMA and
//   non-FMA variants; these are plain IEEE additions and multiplications (the build
//   forbids FMA contraction), the same on every x86-64 CPU and at every vector width.
//
// Method. Reduction by the nearest multiple k of pi/2, r = x - k pi/2, with pi/2 split as
// P1 + P2 + P3 (P1 and P2 with 33 significant bits, so k P1 and k P2 are exact for
// |k| < 2^20; x - k P1 is exact by Sterbenz's lemma); then Taylor polynomials in r^2 on
// |r| <= pi/4, two terms beyond what double precision needs there (truncation < 1e-19),
// and the quadrant's swap and signs as bit operations. Accuracy (tests/test_sincos.cpp,
// against long double): within 2 ulp of the result for |x| <= 4 pi and 3 ulp for |x| <=
// kSinCosMaxAngle, and within 2^-52 absolute (measured on 3e7 random angles: 1.46 ulp and
// 2.44 ulp, 1.75 2^-53; libm: 0.5-1 ulp; a rotation's error is that of the vertices'
// coordinates, 1e-16 of a grain's size, far below any overlap that matters). Beyond
// kSinCosMaxAngle, and for NaN and infinities, the value comes from std::sin / std::cos (a
// grain that has turned 150,000 times: never in practice).
#include <bit>
#include <cmath>
#include <cstdint>

namespace polydem {

/// Largest |angle| [rad] that sincos computes itself (k = round(2x/pi) stays < 2^20).
inline constexpr double kSinCosMaxAngle = 1.0e6;

namespace sincos_detail {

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

}  // namespace sincos_detail

/// s = sin x, c = cos x (see above for the accuracy). Bit-identical to sincos_block.
inline void sincos(double x, double& s, double& c) {
  if (std::fabs(x) <= kSinCosMaxAngle) {
    sincos_detail::kernel(x, s, c);
  } else {
    s = std::sin(x);
    c = std::cos(x);
  }
}

/// s[k], c[k] = sincos(x[k]) for k < n, bit for bit, with the polynomial in vector lanes.
void sincos_block(const double* x, double* s, double* c, std::size_t n);

}  // namespace polydem
