#include "polydem/block_ops.hpp"

#include <atomic>
#include <cmath>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace polydem {

namespace {

std::atomic<bool> g_lanes_allowed{true};

// out[W k + c] = src[k stride + c] / d for k in [k0, n), c < W (W = 1 or 2): the strided
// divisions one state at a time, for the lanes' tail and where there are no lanes.
template <int W>
void divide_strided_scalar(const double* src, std::size_t stride, double d, double* out, std::size_t k0,
                           std::size_t n) {
  for (std::size_t k = k0; k < n; ++k)
    for (int c = 0; c < W; ++c) out[W * k + c] = src[k * stride + c] / d;
}

#if defined(__x86_64__) && defined(__GNUC__)
const bool g_avx512 = __builtin_cpu_supports("avx512f");
bool lanes() { return g_avx512 && g_lanes_allowed.load(std::memory_order_relaxed); }

// GCC 12 warns about the intentionally undefined source operands inside its own AVX-512
// intrinsics (-Wmaybe-uninitialized false positive); it does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

// Eight lanes; the tail in masked lanes (masked-off lanes do not divide, so no flag is
// raised by their contents).
__attribute__((target("avx512f"))) void divide_avx512(double* x, std::size_t n, double d) {
  const __m512d v = _mm512_set1_pd(d);
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8) _mm512_storeu_pd(x + k, _mm512_div_pd(_mm512_loadu_pd(x + k), v));
  if (k < n) {
    const __mmask8 m = static_cast<__mmask8>((1u << (n - k)) - 1u);
    _mm512_mask_storeu_pd(x + k, m, _mm512_maskz_div_pd(m, _mm512_maskz_loadu_pd(m, x + k), v));
  }
}

__attribute__((target("avx512f"))) void divide_pairs_avx512(const double* num, const double* den, double* out,
                                                            std::size_t n) {
  // Four vectors per pass: their eight components over their four scalars, each twice.
  const __m512i twice = _mm512_set_epi64(3, 3, 2, 2, 1, 1, 0, 0);
  std::size_t k = 0;
  for (; k + 4 <= n; k += 4) {
    const __m512d d = _mm512_permutexvar_pd(twice, _mm512_castpd256_pd512(_mm256_loadu_pd(den + k)));
    _mm512_storeu_pd(out + 2 * k, _mm512_div_pd(_mm512_loadu_pd(num + 2 * k), d));
  }
  if (k < n) {
    const unsigned left = static_cast<unsigned>(n - k);
    const __mmask8 md = static_cast<__mmask8>((1u << left) - 1u), m = static_cast<__mmask8>((1u << (2 * left)) - 1u);
    const __m512d d = _mm512_permutexvar_pd(twice, _mm512_maskz_loadu_pd(md, den + k));
    _mm512_mask_storeu_pd(out + 2 * k, m, _mm512_maskz_div_pd(m, _mm512_maskz_loadu_pd(m, num + 2 * k), d));
  }
}

__attribute__((target("avx512f"))) void divide_each_avx512(const double* num, const double* den, double* out,
                                                           std::size_t n) {
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8)
    _mm512_storeu_pd(out + k, _mm512_div_pd(_mm512_loadu_pd(num + k), _mm512_loadu_pd(den + k)));
  if (k < n) {
    const __mmask8 m = static_cast<__mmask8>((1u << (n - k)) - 1u);
    _mm512_mask_storeu_pd(out + k, m,
                          _mm512_maskz_div_pd(m, _mm512_maskz_loadu_pd(m, num + k), _mm512_maskz_loadu_pd(m, den + k)));
  }
}

// The W doubles of 8 / W states from state k on (W = 1 or 2), in one register, loaded at
// the states' own width (two states per 128-bit register for W = 1).
template <int W>
__attribute__((target("avx512f"), always_inline)) inline __m512d strided8(const double* src, std::size_t stride,
                                                                          std::size_t k) {
  __m128d q[4];
  for (int h = 0; h < 4; ++h) {
    const double* at = src + (k + (W == 2 ? h : 2 * h)) * stride;
    q[h] = W == 2 ? _mm_loadu_pd(at) : _mm_loadh_pd(_mm_load_sd(at), at + stride);
  }
  const __m256d lo = _mm256_insertf128_pd(_mm256_castpd128_pd256(q[0]), q[1], 1);
  const __m256d hi = _mm256_insertf128_pd(_mm256_castpd128_pd256(q[2]), q[3], 1);
  return _mm512_insertf64x4(_mm512_castpd256_pd512(lo), hi, 1);
}

// out[W k + c] = src[k stride + c] / d; the tail one state at a time.
template <int W>
__attribute__((target("avx512f"))) void divide_strided_avx512(const double* src, std::size_t stride, double d,
                                                              double* out, std::size_t n) {
  constexpr std::size_t kStates = 8 / W;
  const __m512d v = _mm512_set1_pd(d);
  std::size_t k = 0;
  for (; k + kStates <= n; k += kStates) _mm512_storeu_pd(out + W * k, _mm512_div_pd(strided8<W>(src, stride, k), v));
  divide_strided_scalar<W>(src, stride, d, out, k, n);
}

__attribute__((target("avx512f"))) void sqrt_avx512(double* x, std::size_t n) {
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8) _mm512_storeu_pd(x + k, _mm512_sqrt_pd(_mm512_loadu_pd(x + k)));
  if (k < n) {
    const __mmask8 m = static_cast<__mmask8>((1u << (n - k)) - 1u);
    _mm512_mask_storeu_pd(x + k, m, _mm512_maskz_sqrt_pd(m, _mm512_maskz_loadu_pd(m, x + k)));
  }
}

// Four vertices from body + k to world + k in the lanes of m (two per vertex): lane 2v
// holds vertex v's x, 2v + 1 its y, and x' = c bx - s by, y' = s bx + c by, each with
// rotate's operands in its order (a NaN result keeps the payload of the same operand).
__attribute__((target("avx512f"), always_inline)) inline void place4(const Vec2* body, Vec2* world, std::uint32_t k,
                                                                     __mmask8 m, __m512d cc, __m512d ss, __m512d p) {
  constexpr __mmask8 kX = 0x55;  // the x lanes
  const __m512d b = _mm512_maskz_loadu_pd(m, &body[k].x);
  const __m512d t1 = _mm512_mul_pd(cc, b);                           // c bx, c by
  const __m512d t2 = _mm512_mul_pd(ss, _mm512_permute_pd(b, 0x55));  // s by, s bx
  const __m512d r = _mm512_mask_sub_pd(_mm512_add_pd(t2, t1), kX, t1, t2);
  _mm512_mask_storeu_pd(&world[k].x, m, _mm512_add_pd(p, r));
}

// One grain at a time: its cosine, sine and position in every lane (x, y pairs), its first
// eight vertices in two passes whose masks come from its vertex count (a loop over the
// passes, which mispredicts its exit at grains whose count differs from the last's, made
// the predictor's stage 3 % slower), any further ones four per pass. A masked-off lane
// neither loads nor stores, nor faults.
__attribute__((target("avx512f"))) void place_avx512(const Vec2* body, Vec2* world, const std::uint32_t* off,
                                                     const double* pos, std::size_t stride, const double* c,
                                                     const double* s, std::size_t n) {
  for (std::size_t g = 0; g < n; ++g) {
    const __m512d cc = _mm512_set1_pd(c[g]), ss = _mm512_set1_pd(s[g]);
    const __m512d p = _mm512_castps_pd(_mm512_broadcast_f32x4(_mm_castpd_ps(_mm_loadu_pd(pos + g * stride))));
    const std::uint32_t k0 = off[g], end = off[g + 1], cnt = end - k0;
    const unsigned lanes = cnt >= 8 ? 0xffffu : (1u << (2 * cnt)) - 1u;  // two per vertex, for the first eight
    place4(body, world, k0, static_cast<__mmask8>(lanes), cc, ss, p);
    place4(body, world, k0 + 4, static_cast<__mmask8>(lanes >> 8), cc, ss, p);
    for (std::uint32_t k = k0 + 8; k < end; k += 4) {
      const unsigned left = end - k < 4 ? end - k : 4;
      place4(body, world, k, static_cast<__mmask8>((1u << (2 * left)) - 1u), cc, ss, p);
    }
  }
}

#pragma GCC diagnostic pop
#endif

}  // namespace

namespace detail {
void set_block_ops_lanes(bool enabled) { g_lanes_allowed.store(enabled, std::memory_order_relaxed); }
bool block_ops_lanes() {
#if defined(__x86_64__) && defined(__GNUC__)
  return lanes();
#else
  return false;
#endif
}
}  // namespace detail

void divide_block(double* x, std::size_t n, double d) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (lanes()) return divide_avx512(x, n, d);
#endif
  for (std::size_t k = 0; k < n; ++k) x[k] = x[k] / d;
}

void divide_pairs_block(const double* num, const double* den, double* out, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (lanes()) return divide_pairs_avx512(num, den, out, n);
#endif
  for (std::size_t k = 0; k < n; ++k) {
    out[2 * k] = num[2 * k] / den[k];
    out[2 * k + 1] = num[2 * k + 1] / den[k];
  }
}

void divide_each_block(const double* num, const double* den, double* out, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (lanes()) return divide_each_avx512(num, den, out, n);
#endif
  for (std::size_t k = 0; k < n; ++k) out[k] = num[k] / den[k];
}

void divide_strided_pairs_block(const double* src, std::size_t stride, double d, double* out, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (lanes()) return divide_strided_avx512<2>(src, stride, d, out, n);
#endif
  divide_strided_scalar<2>(src, stride, d, out, 0, n);
}

void divide_strided_block(const double* src, std::size_t stride, double d, double* out, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (lanes()) return divide_strided_avx512<1>(src, stride, d, out, n);
#endif
  divide_strided_scalar<1>(src, stride, d, out, 0, n);
}

void sqrt_block(double* x, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (lanes()) return sqrt_avx512(x, n);
#endif
  for (std::size_t k = 0; k < n; ++k) x[k] = std::sqrt(x[k]);
}

void place_vertices_block(const Vec2* body, Vec2* world, const std::uint32_t* off, const double* pos,
                          std::size_t stride, const double* c, const double* s, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (lanes()) return place_avx512(body, world, off, pos, stride, c, s, n);
#endif
  for (std::size_t g = 0; g < n; ++g) {
    const Vec2 p{pos[g * stride], pos[g * stride + 1]};
    for (std::uint32_t k = off[g]; k < off[g + 1]; ++k) world[k] = p + rotate(body[k], c[g], s[g]);
  }
}

}  // namespace polydem
