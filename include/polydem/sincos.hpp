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
// P1 + P2 + P3 (P1 and P2 with at most 33 significant bits, so k P1 and k P2 are exact for
// |k| < 2^20; x - k P1 is exact by Sterbenz's lemma, and so is its difference with k P2;
// only k P3 is rounded); then Taylor polynomials in r^2 on |r| <= pi/4, carried beyond
// what double precision needs there (truncation < 1e-19 for the sine, 3e-18 = 0.02 ulp for
// the cosine), and the quadrant's swap and signs as bit operations. Accuracy (tests/test_sincos.cpp,
// against long double): within 2 ulp of the result for |x| <= 4 pi and 3 ulp for |x| <=
// kSinCosMaxAngle, and within 2^-52 absolute (measured on 3e7 random angles: 1.46 ulp and
// 2.44 ulp, 1.75 2^-53; libm: 0.5-1 ulp; a rotation's error is that of the vertices'
// coordinates, 1e-16 of a grain's size, far below any overlap that matters). Beyond
// kSinCosMaxAngle, and for NaN and infinities, the value comes from std::sin / std::cos (a
// grain that has turned 150,000 times: never in practice).
#include <cstddef>

namespace polydem {

/// Largest |angle| [rad] that sincos computes itself (k = round(2x/pi) stays < 2^20).
inline constexpr double kSinCosMaxAngle = 1.0e6;

/// s = sin x, c = cos x (see above for the accuracy). Bit-identical to sincos_block. Out of
/// line, like sincos_block: compiled in src/sincos.cpp with the build's no-FMA flag, so a
/// caller's own flags cannot change the bits.
void sincos(double x, double& s, double& c);

/// s[k], c[k] = sincos(x[k]) for k < n, bit for bit, with the polynomial in vector lanes.
/// x must not overlap s or c.
void sincos_block(const double* x, double* s, double* c, std::size_t n);

}  // namespace polydem
