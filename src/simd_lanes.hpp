#pragma once
// AVX-512 helpers shared by the eight-lane kernels (overlap_batch.cpp, damping_lanes.cpp):
// the 8x8 transpose of doubles (rows in, columns out, permutes only) and the exact
// negation of the scalar code's unary minus.
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <cstdint>

namespace polydem::simd {

// In-register transpose of eight rows of eight doubles: r[l][j] -> r[j][l]. Three
// stages of two-source permutes: element pairs, then 128-bit, then 256-bit blocks.
__attribute__((target("avx512f"), always_inline)) inline void transpose8(__m512d* r) {
  // Stage 2 picks elements {0,1 | 4,5} (lo2) or {2,3 | 6,7} (hi2) of two stage-1 rows;
  // stage 3 the low (lo3) or high (hi3) half of each of two stage-2 rows.
  const __m512i lo2 = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0), hi2 = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
  const __m512i lo3 = _mm512_set_epi64(11, 10, 9, 8, 3, 2, 1, 0), hi3 = _mm512_set_epi64(15, 14, 13, 12, 7, 6, 5, 4);
  __m512d a[8], b[8];
  for (int p = 0; p < 4; ++p) {
    // a[2p] = (r_2p[0] r_2p+1[0] r_2p[2] r_2p+1[2] ...), a[2p+1] the odd elements.
    a[2 * p] = _mm512_unpacklo_pd(r[2 * p], r[2 * p + 1]);
    a[2 * p + 1] = _mm512_unpackhi_pd(r[2 * p], r[2 * p + 1]);
  }
  for (int h = 0; h < 2; ++h) {
    // Rows 4h..4h+3: b[4h + e] holds element e (low half) and e + 4 (high half).
    b[4 * h + 0] = _mm512_permutex2var_pd(a[4 * h + 0], lo2, a[4 * h + 2]);
    b[4 * h + 1] = _mm512_permutex2var_pd(a[4 * h + 1], lo2, a[4 * h + 3]);
    b[4 * h + 2] = _mm512_permutex2var_pd(a[4 * h + 0], hi2, a[4 * h + 2]);
    b[4 * h + 3] = _mm512_permutex2var_pd(a[4 * h + 1], hi2, a[4 * h + 3]);
  }
  for (int e = 0; e < 4; ++e) {
    r[e] = _mm512_permutex2var_pd(b[e], lo3, b[4 + e]);
    r[4 + e] = _mm512_permutex2var_pd(b[e], hi3, b[4 + e]);
  }
}

// -x as C++'s unary minus computes it: a flip of the sign bit (0 - x differs at x = +0).
__attribute__((target("avx512f"), always_inline)) inline __m512d negate(__m512d x) {
  return _mm512_castsi512_pd(
      _mm512_xor_si512(_mm512_castpd_si512(x), _mm512_set1_epi64(static_cast<std::int64_t>(0x8000000000000000ull))));
}

}  // namespace polydem::simd
#endif
