#include "polydem/gear_lanes.hpp"

#include "polydem/block_ops.hpp"
#include "polydem/grains.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace polydem::gear {

namespace {

static_assert(kOrder == 6, "the lanes below are written for six derivatives");
static_assert(sizeof(std::array<Vec2, kOrder>) == 12 * sizeof(double) &&
                  sizeof(std::array<double, kOrder>) == 6 * sizeof(double),
              "a Gear state is its derivatives' doubles, x and y interleaved");

#if defined(__x86_64__) && defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

// The eight doubles of v at p, as two halves: the next passes read single values of the
// state soon after, and a load is served from the store buffer only out of a store that
// holds it whole and is not masked (masked stores made the stage ~50 % slower).
__attribute__((target("avx512f"), always_inline)) inline void store2(double* p, __m512d v) {
  _mm256_storeu_pd(p, _mm512_castpd512_pd256(v));
  _mm256_storeu_pd(p + 4, _mm512_extractf64x4_pd(v, 1));
}

// correct: r_k += delta c_k with delta = a h - r_2 (a Vec2's x and y, or an angle's), the
// products and sums of gear::correct on the same operands in the same order. An x, y state
// is two registers, r_0..r_3 and r_4, r_5 (x, y pairs), with delta's x and y in every pair
// of lanes; an angle's state one register, its six derivatives in lanes 0..5.
__attribute__((target("avx512f"))) void correct_avx512(std::array<Vec2, kOrder>* lin, std::array<double, kOrder>* ang,
                                                       const double* acc, const double* turn, const Motion* motion,
                                                       std::size_t n, double h) {
  const double* const c = kCorrector.data();
  const __m512d lo = _mm512_set_pd(c[3], c[3], c[2], c[2], c[1], c[1], c[0], c[0]);
  const __m512d hi = _mm512_set_pd(0, 0, 0, 0, c[5], c[5], c[4], c[4]);
  const __m512d all = _mm512_set_pd(0, 0, c[5], c[4], c[3], c[2], c[1], c[0]);
  const __m128d hh = _mm_set1_pd(h);
  for (std::size_t i = 0; i < n; ++i) {
    if (motion[i] != Motion::Free) continue;
    double* const p = &lin[i][0].x;
    const __m128d d = _mm_sub_pd(_mm_mul_pd(_mm_loadu_pd(acc + 2 * i), hh), _mm_loadu_pd(p + 4));
    const __m512d dd = _mm512_castps_pd(_mm512_broadcast_f32x4(_mm_castpd_ps(d)));
    store2(p, _mm512_add_pd(_mm512_loadu_pd(p), _mm512_mul_pd(dd, lo)));
    _mm256_storeu_pd(p + 8,
                     _mm512_castpd512_pd256(_mm512_add_pd(_mm512_maskz_loadu_pd(0x0f, p + 8), _mm512_mul_pd(dd, hi))));
    double* const q = ang[i].data();
    const __m512d da = _mm512_set1_pd(turn[i] * h - q[2]);
    const __m512d r = _mm512_add_pd(_mm512_maskz_loadu_pd(0x3f, q), _mm512_mul_pd(da, all));
    _mm256_storeu_pd(q, _mm512_castpd512_pd256(r));
    _mm_storeu_pd(q + 4, _mm256_castpd256_pd128(_mm512_extractf64x4_pd(r, 1)));
  }
}

#pragma GCC diagnostic pop
#endif

}  // namespace

void correct_block(std::array<Vec2, kOrder>* lin, std::array<double, kOrder>* ang, const double* acc,
                   const double* turn, const Motion* motion, std::size_t n, double half_dt2) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (detail::block_ops_lanes()) return correct_avx512(lin, ang, acc, turn, motion, n, half_dt2);
#endif
  for (std::size_t i = 0; i < n; ++i) {
    if (motion[i] != Motion::Free) continue;
    correct(lin[i], Vec2{acc[2 * i], acc[2 * i + 1]}, half_dt2);
    correct(ang[i], turn[i], half_dt2);
  }
}

}  // namespace polydem::gear
