#pragma once
// AVX-512 helpers shared by the eight-lane kernels (overlap_batch.cpp, damping_lanes.cpp,
// law_lanes.cpp): the 8x8 transpose of doubles (rows in, columns out, permutes only), the
// exact negation of the scalar code's unary minus, eight pairs of doubles loaded into
// two vectors, and the switch that says whether a kernel's lanes run.
#include <atomic>
#include <cstddef>
#include <cstdint>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

// Around a file's AVX-512 code: GCC 12 warns about the intentionally undefined source
// operands inside its own AVX-512 intrinsics (-Wuninitialized false positives) and about
// the ABI of vector arguments of always-inline helpers (-Wpsabi); neither applies.
#define POLYDEM_SIMD_WARNINGS_OFF                                              \
  _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic ignored \"-Wpsabi\"") \
      _Pragma("GCC diagnostic ignored \"-Wuninitialized\"")                    \
          _Pragma("GCC diagnostic ignored \"-Wmaybe-uninitialized\"")
#define POLYDEM_SIMD_WARNINGS_ON _Pragma("GCC diagnostic pop")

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

// The two doubles at base + stride * idx[l] in the low 128 bits, at idx[k] in the high.
__attribute__((target("avx512f"), always_inline)) inline __m256d two_pairs(const double* base, std::size_t stride,
                                                                           const std::uint32_t* idx, int l, int k) {
  return _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(base + stride * idx[l])),
                              _mm_loadu_pd(base + stride * idx[k]), 1);
}
// Lane l = (x, y), the two doubles at base + stride * idx[l]: eight 16-byte loads put
// together (blocks of 128 bits (0, 2, 4, 6) and (1, 3, 5, 7), so that unpacking the low
// and the high elements of each block gives lanes 0..7 in order), not gathers, which
// cost this CPU ~3 ns per eight values (docs/performance.md, "The law in vector lanes").
__attribute__((target("avx512f"), always_inline)) inline void pairs8(const double* base, std::size_t stride,
                                                                     const std::uint32_t* idx, __m512d& x, __m512d& y) {
  const __m512d even = _mm512_insertf64x4(_mm512_castpd256_pd512(two_pairs(base, stride, idx, 0, 2)),
                                          two_pairs(base, stride, idx, 4, 6), 1);
  const __m512d odd = _mm512_insertf64x4(_mm512_castpd256_pd512(two_pairs(base, stride, idx, 1, 3)),
                                         two_pairs(base, stride, idx, 5, 7), 1);
  x = _mm512_unpacklo_pd(even, odd);
  y = _mm512_unpackhi_pd(even, odd);
}

}  // namespace polydem::simd
#endif

namespace polydem::simd {
// Whether an eight-lane kernel runs: the CPU has AVX-512F, and the kernel's testing hook
// (detail::set_*_lanes) allows it.
class LanesSwitch {
 public:
  bool on() const { return cpu_ && allowed_.load(std::memory_order_relaxed); }
  void allow(bool allowed) { allowed_.store(allowed, std::memory_order_relaxed); }

 private:
#if defined(__x86_64__) && defined(__GNUC__)
  bool cpu_ = __builtin_cpu_supports("avx512f");
#else
  bool cpu_ = false;
#endif
  std::atomic<bool> allowed_{true};
};
}  // namespace polydem::simd
