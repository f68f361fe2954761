// Overlap of eight polygon pairs per pass (intersect_convex_batch; docs/performance.md,
// "Eight pairs per pass").
//
// intersect_convex spends most of its time in dependency chains that are short in work
// and long in latency: the crossing search (bit tricks on the side masks), two divisions
// for the crossing points, the Green sums and the square root of the contact line. One
// pair at a time, the core waits on each. Here every AVX-512 lane holds a different pair
// and runs the two-crossing path of overlap.cpp (two_crossings) step for step: the same
// IEEE operations on the same operands in the same order (no FMA: -ffp-contract=off), so
// each lane's result has the bits the scalar kernel gives. The lanes also settle the
// pairs whose boxes overlap but whose polygons are plainly apart (the scalar rules give
// no overlap for them, see `separate`). A lane whose pair leaves these cases
// (containment, four or more crossings, a vertex exactly on an edge line, a short chord,
// more than 8 vertices) is recomputed by intersect_convex itself: there is one rule
// book, and the batch only runs its commonest chapters faster.
//
// Layout: lane l = pair l. Vertex i of polygon a of every pair is one register
// (ax[i], ay[i]), filled by transposing the eight pairs' vertex arrays (8x8 blocks of
// doubles), not by gathers. Side matrix entries are stored as db[8k + i][lane] and the
// few entries a lane needs later are gathered with per-lane indices.
#include "polydem/overlap.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include "overlap_rules.hpp"
#include "simd_lanes.hpp"

namespace polydem {

#if defined(__x86_64__) && defined(__GNUC__)
namespace {

constexpr int kLanes = 8;  // pairs per pass
constexpr int kVerts = overlap_rules::kTwoCrossingMaxVertices;  // as two_crossings in overlap.cpp
static_assert(kVerts == 8, "a polygon's vertices are the eight lanes of one register");

const bool g_cpu_batch = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd");
const bool g_cpu_vbmi2 = g_cpu_batch && __builtin_cpu_supports("avx512vbmi2");
bool g_use_vbmi2 = g_cpu_vbmi2;  // detail::set_overlap_batch_vbmi2

// GCC 12 warns about the intentionally undefined source operands inside its own AVX-512
// intrinsics (-Wuninitialized false positive) and about the ABI of vector arguments of
// the always-inline helpers; neither applies.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wpsabi"

#define POLYDEM_BATCH_TARGET __attribute__((target("avx512f,avx512cd"), always_inline)) inline

// The lane results are stored as Overlap's fields in this order (see batch8's end).
static_assert(offsetof(Overlap, area) == 0 && offsetof(Overlap, centroid) == 8 && offsetof(Overlap, p1) == 24 &&
              offsetof(Overlap, p2) == 40 && offsetof(Overlap, normal) == 56 && offsetof(Overlap, length) == 72 &&
              offsetof(Overlap, crossings) == 80 && sizeof(int) == 4 && offsetof(Overlap, depth) == 88 &&
              offsetof(Overlap, chord) == 96 && sizeof(Overlap) == 112 && sizeof(Vec2) == 16);

struct Poly8 {
  __m512d x[kVerts], y[kVerts], ex[kVerts], ey[kVerts];  // relative to the pair's origin
  __mmask8 has[kVerts];                                   // lanes whose polygon has vertex i
  __mmask8 nan;                                           // lanes with a NaN coordinate
  __m512d lo_x, hi_x, lo_y, hi_y;
};

// Vertices of one polygon per lane, shifted to the lane's origin (ox, oy), edge vectors
// e_i = v_{i+1} - v_i of the shifted values (cyclic at the lane's own vertex count) and
// the bounding box: the values load() / get512 of overlap.cpp give.
POLYDEM_BATCH_TARGET void load8(const double* const* src, const std::int64_t* count, __m512i cnt, __m512d ox,
                                __m512d oy, Poly8& p) {
  __m512d lo[8], hi[8];
  for (int l = 0; l < kLanes; ++l) {
    const int k = static_cast<int>(count[l]);
    const __mmask8 mlo = static_cast<__mmask8>(k >= 4 ? 0xff : (1u << (2 * k)) - 1u);
    const __mmask8 mhi = static_cast<__mmask8>(k > 4 ? (1u << (2 * (k - 4))) - 1u : 0u);
    lo[l] = _mm512_maskz_loadu_pd(mlo, src[l]);
    // (The pointer to doubles 8.. is formed only where the polygon has them.)
    hi[l] = k > 4 ? _mm512_maskz_loadu_pd(mhi, src[l] + 8) : _mm512_setzero_pd();
  }
  simd::transpose8(lo);  // lo[2i] = x of vertex i, lo[2i+1] = y (i < 4)
  simd::transpose8(hi);  // vertices 4..7
  for (int i = 0; i < 4; ++i) {
    p.x[i] = _mm512_sub_pd(lo[2 * i], ox);
    p.y[i] = _mm512_sub_pd(lo[2 * i + 1], oy);
    p.x[4 + i] = _mm512_sub_pd(hi[2 * i], ox);
    p.y[4 + i] = _mm512_sub_pd(hi[2 * i + 1], oy);
  }
  for (int i = 0; i < kVerts; ++i) p.has[i] = _mm512_cmpgt_epi64_mask(cnt, _mm512_set1_epi64(i));
  // NaN: min/max would drop it from the box, in an order other than get512's.
  p.nan = 0;
  for (int i = 0; i < kVerts; ++i) p.nan |= _mm512_mask_cmp_pd_mask(p.has[i], p.x[i], p.y[i], _CMP_UNORD_Q);
  for (int i = 0; i < kVerts; ++i) {
    const __mmask8 next = (i + 1 < kVerts) ? p.has[i + 1] : __mmask8(0);
    const __m512d nx = (i + 1 < kVerts) ? _mm512_mask_blend_pd(next, p.x[0], p.x[i + 1]) : p.x[0];
    const __m512d ny = (i + 1 < kVerts) ? _mm512_mask_blend_pd(next, p.y[0], p.y[i + 1]) : p.y[0];
    p.ex[i] = _mm512_sub_pd(nx, p.x[i]);
    p.ey[i] = _mm512_sub_pd(ny, p.y[i]);
  }
  // Vertices past a lane's count become copies of its vertex 0 with edge 0: then every
  // side-matrix entry of such a vertex repeats an entry of vertex 0, so the matrices can
  // be formed and scanned for exact zeros without per-entry masks (the violation bits
  // of these entries are cleared afterwards).
  for (int i = 3; i < kVerts; ++i) {
    p.x[i] = _mm512_mask_blend_pd(p.has[i], p.x[0], p.x[i]);
    p.y[i] = _mm512_mask_blend_pd(p.has[i], p.y[0], p.y[i]);
    p.ex[i] = _mm512_mask_blend_pd(p.has[i], p.ex[0], p.ex[i]);
    p.ey[i] = _mm512_mask_blend_pd(p.has[i], p.ey[0], p.ey[i]);
  }
  p.lo_x = p.hi_x = p.x[0];
  p.lo_y = p.hi_y = p.y[0];
  for (int i = 1; i < kVerts; ++i) {
    p.lo_x = _mm512_min_pd(p.lo_x, p.x[i]);
    p.hi_x = _mm512_max_pd(p.hi_x, p.x[i]);
    p.lo_y = _mm512_min_pd(p.lo_y, p.y[i]);
    p.hi_y = _mm512_max_pd(p.hi_y, p.y[i]);
  }
}

struct G3v {
  __m512d a, x, y;
};

// Green terms of the piece u -> v (overlap.cpp, piece()).
POLYDEM_BATCH_TARGET G3v piece8(__m512d ux, __m512d uy, __m512d vx, __m512d vy) {
  const __m512d c = _mm512_sub_pd(_mm512_mul_pd(ux, vy), _mm512_mul_pd(uy, vx));
  return {c, _mm512_mul_pd(_mm512_add_pd(ux, vx), c), _mm512_mul_pd(_mm512_add_pd(uy, vy), c)};
}

// The fixed tree order of chain_sum in overlap.cpp.
POLYDEM_BATCH_TARGET __m512d tree8(const __m512d* l) {
  return _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(l[0], l[4]), _mm512_add_pd(l[2], l[6])),
                       _mm512_add_pd(_mm512_add_pd(l[1], l[5]), _mm512_add_pd(l[3], l[7])));
}

// The sum of the six boundary terms in two_crossings' order.
POLYDEM_BATCH_TARGET __m512d sum6(__m512d u1, __m512d ub, __m512d u2, __m512d u3, __m512d ua, __m512d u4) {
  return _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(u1, ub), _mm512_add_pd(u2, u3)), _mm512_add_pd(ua, u4));
}

// Cyclic successor k + 1 of a vertex index (0 after cnt - 1).
POLYDEM_BATCH_TARGET __m512i next_index(__m512i k, __m512i cnt) {
  const __m512i k1 = _mm512_add_epi64(k, _mm512_set1_epi64(1));
  return _mm512_maskz_mov_epi64(_mm512_cmpneq_epi64_mask(k1, cnt), k1);
}

// chain_masks + chain_sum of overlap.cpp per lane: the edges strictly between `from` and
// `to` with weight +1, or edge `from` with weight -1 when from == to; the eight vertex
// terms summed in the fixed tree ((l0 + l4) + (l2 + l6)) + ((l1 + l5) + (l3 + l7)).
// Terms of vertices >= nmax (no lane has them) are +0, as the masks would make them.
POLYDEM_BATCH_TARGET G3v chain8(const Poly8& p, __m512i n, int nmax, __m512i from, __m512i to) {
  const __m512i one = _mm512_set1_epi64(1);
  const __mmask8 same = _mm512_cmpeq_epi64_mask(from, to);
  const __m512i f1 = _mm512_add_epi64(from, one);
  const __m512i s = _mm512_maskz_mov_epi64(_mm512_cmpneq_epi64_mask(f1, n), f1);
  const __m512i len0 = _mm512_sub_epi64(_mm512_sub_epi64(to, from), one);
  const __m512i len = _mm512_mask_add_epi64(len0, _mm512_cmplt_epi64_mask(len0, _mm512_setzero_si512()), len0, n);
  const __m512i low = _mm512_sub_epi64(_mm512_sllv_epi64(one, len), one);
  const __m512i all = _mm512_sub_epi64(_mm512_sllv_epi64(one, n), one);
  const __m512i rot = _mm512_and_si512(
      _mm512_or_si512(_mm512_sllv_epi64(low, s), _mm512_srlv_epi64(low, _mm512_sub_epi64(n, s))), all);
  const __m512i pos = _mm512_maskz_mov_epi64(static_cast<__mmask8>(~same), rot);
  const __m512i neg = _mm512_maskz_mov_epi64(same, _mm512_sllv_epi64(one, from));
  const __m512d z = _mm512_setzero_pd();
  __m512d la[8], lx[8], ly[8];
  for (int i = nmax; i < kVerts; ++i) la[i] = lx[i] = ly[i] = z;
  for (int i = 0; i < nmax; ++i) {
    const __m512i bit = _mm512_set1_epi64(std::int64_t(1) << i);
    const __mmask8 mp = _mm512_test_epi64_mask(pos, bit), mn = _mm512_test_epi64_mask(neg, bit);
    const __m512d c = _mm512_sub_pd(_mm512_mul_pd(p.x[i], p.ey[i]), _mm512_mul_pd(p.y[i], p.ex[i]));
    const __m512d mx = _mm512_mul_pd(_mm512_add_pd(_mm512_add_pd(p.x[i], p.x[i]), p.ex[i]), c);
    const __m512d my = _mm512_mul_pd(_mm512_add_pd(_mm512_add_pd(p.y[i], p.y[i]), p.ey[i]), c);
    la[i] = _mm512_mask_sub_pd(_mm512_maskz_mov_pd(mp, c), mn, z, c);
    lx[i] = _mm512_mask_sub_pd(_mm512_maskz_mov_pd(mp, mx), mn, z, mx);
    ly[i] = _mm512_mask_sub_pd(_mm512_maskz_mov_pd(mp, my), mn, z, my);
  }
  return {tree8(la), tree8(lx), tree8(ly)};
}

// Per-lane element [q][lane] of an array laid out as rows of eight lanes, in the lanes
// of `m` (others 0: their indices need not be in range and are not read).
POLYDEM_BATCH_TARGET __m512d pick(const double* rows, __m512i q, __m512i lane, __mmask8 m) {
  return _mm512_mask_i64gather_pd(_mm512_setzero_pd(), m, _mm512_add_epi64(_mm512_slli_epi64(q, 3), lane), rows, 8);
}

// Index of the lowest set bit (x != 0; 63 for x == 0: such a lane is not live, and every
// use of the result below is masked by `live`).
POLYDEM_BATCH_TARGET __m512i lowest_bit(__m512i x) {
  const __m512i iso = _mm512_and_si512(x, _mm512_sub_epi64(_mm512_setzero_si512(), x));
  return _mm512_and_si512(_mm512_sub_epi64(_mm512_set1_epi64(63), _mm512_lzcnt_epi64(iso)), _mm512_set1_epi64(63));
}

struct SideBits {
  __m512i nb, na;  // violation bits of the two side matrices at bit 8k + i (unmasked)
  __m512d tiny;    // min |vb va| over the entries: 0 when either matrix has an exact zero
};

// Side matrices as pair_setup_avx512 forms them: db[8k + i] = side of b's vertex k
// with respect to a's edge line i, va = side of a's vertex i with respect to b's edge
// line k, for k < mmax, i < nmax (the batch's largest polygons; entries of lanes with
// fewer vertices repeat vertex 0's, see load8). The violation bits (< 0) are the sign
// bits: the entries are visited from bit 63 down to bit 0 and each shifts in one bit
// (skipped entries shift in zeros). A sign bit equals "< 0" except for -0 and NaN: any
// exact zero sends the lane to the scalar kernel (tiny == 0, which underflow can only
// make more cautious), and NaN cannot occur for finite coordinates below
// kTameCoordinate (`tame`; lanes with a NaN coordinate are handed over before this).
#define POLYDEM_SIDE_MATRIX8(NAME, TARGET, SHIFT_IN)                                                          \
  __attribute__((target(TARGET))) void NAME(const Poly8& A, const Poly8& B, int nmax, int mmax,               \
                                            double (*db)[kLanes], SideBits& out) {                            \
    __m512i NB = _mm512_setzero_si512(), NA = _mm512_setzero_si512();                                        \
    __m512d tiny = _mm512_set1_pd(1.0);                                                                       \
    const __m128i skip = _mm_cvtsi32_si128(kVerts - nmax);                                                    \
    for (int k = mmax - 1; k >= 0; --k) {                                                                     \
      NB = _mm512_sll_epi64(NB, skip);                                                                        \
      NA = _mm512_sll_epi64(NA, skip);                                                                        \
      const __m512d bx = B.x[k], by = B.y[k], bex = B.ex[k], bey = B.ey[k];                                   \
      for (int i = nmax - 1; i >= 0; --i) {                                                                   \
        const __m512d dx = _mm512_sub_pd(A.x[i], bx);                                                         \
        const __m512d dy = _mm512_sub_pd(A.y[i], by);                                                         \
        const __m512d vb = _mm512_sub_pd(_mm512_mul_pd(A.ey[i], dx), _mm512_mul_pd(A.ex[i], dy));             \
        const __m512d va = _mm512_sub_pd(_mm512_mul_pd(bex, dy), _mm512_mul_pd(bey, dx));                     \
        _mm512_store_pd(db[8 * k + i], vb);                                                                   \
        tiny = _mm512_min_pd(tiny, _mm512_abs_pd(_mm512_mul_pd(vb, va)));                                     \
        NB = SHIFT_IN(NB, _mm512_castpd_si512(vb));                                                           \
        NA = SHIFT_IN(NA, _mm512_castpd_si512(va));                                                           \
      }                                                                                                       \
    }                                                                                                         \
    out.nb = NB;                                                                                              \
    out.na = NA;                                                                                              \
    out.tiny = tiny;                                                                                          \
  }
// acc << 1 | sign bit of v: three instructions on AVX-512F, one with VBMI2's double shift.
#define POLYDEM_SHIFT_IN_F(acc, v) _mm512_or_si512(_mm512_add_epi64(acc, acc), _mm512_srli_epi64(v, 63))
#define POLYDEM_SHIFT_IN_VBMI2(acc, v) _mm512_shldi_epi64(acc, v, 1)
POLYDEM_SIDE_MATRIX8(side_matrix8, "avx512f,avx512cd", POLYDEM_SHIFT_IN_F)
POLYDEM_SIDE_MATRIX8(side_matrix8_vbmi2, "avx512f,avx512cd,avx512vbmi2", POLYDEM_SHIFT_IN_VBMI2)
#undef POLYDEM_SIDE_MATRIX8
#undef POLYDEM_SHIFT_IN_F
#undef POLYDEM_SHIFT_IN_VBMI2

// Eight pairs (all with 3..8 vertices). Writes *out[l], *hit[l] of the lanes it settles
// (straight into the caller's arrays) and returns the mask of the lanes left to
// intersect_convex.
__attribute__((target("avx512f,avx512cd"))) unsigned batch8(const OverlapQuery* q, Overlap* const* out,
                                                            bool* const* hit) {
  alignas(64) std::int64_t na[kLanes], nb[kLanes];
  const double* pa[kLanes];
  const double* pb[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    na[l] = static_cast<std::int64_t>(q[l].a.size());
    nb[l] = static_cast<std::int64_t>(q[l].b.size());
    pa[l] = &q[l].a[0].x;
    pb[l] = &q[l].b[0].x;
  }
  const __m512i n = _mm512_load_si512(na), m = _mm512_load_si512(nb);
  const __m512i lane = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0);

  // Local origin o = a[0] of each pair (overlap.cpp: for round-off).
  alignas(64) double o_x[kLanes], o_y[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    o_x[l] = pa[l][0];
    o_y[l] = pa[l][1];
  }
  const __m512d ox = _mm512_load_pd(o_x), oy = _mm512_load_pd(o_y);
  Poly8 A, B;
  load8(pa, na, n, ox, oy, A);
  load8(pb, nb, m, ox, oy, B);

  // Bounding boxes apart: no overlap (decided before anything else, as in two_crossings).
  // A lane with a NaN coordinate goes to intersect_convex whole, before this test.
  const __mmask8 odd = A.nan | B.nan;
  const __mmask8 apart = static_cast<__mmask8>(
      ~odd & (_mm512_cmp_pd_mask(A.hi_x, B.lo_x, _CMP_LE_OQ) | _mm512_cmp_pd_mask(B.hi_x, A.lo_x, _CMP_LE_OQ) |
              _mm512_cmp_pd_mask(A.hi_y, B.lo_y, _CMP_LE_OQ) | _mm512_cmp_pd_mask(B.hi_y, A.lo_y, _CMP_LE_OQ)));

  // Side matrices (side_matrix8) and their violation bits, cleared where no entry exists.
  alignas(64) double db[kVerts * kVerts][kLanes];
  int nmax = 0, mmax = 0;
  for (int l = 0; l < kLanes; ++l) {
    nmax = std::max(nmax, static_cast<int>(na[l]));
    mmax = std::max(mmax, static_cast<int>(nb[l]));
  }
  SideBits sb;
  (g_use_vbmi2 ? side_matrix8_vbmi2 : side_matrix8)(A, B, nmax, mmax, db, sb);
  __m512i NB = sb.nb, NA = sb.na;
  const __m512d tiny = sb.tiny;
  // Bits of the entries that exist (k < m, i < n).
  const __m512i one = _mm512_set1_epi64(1), seven = _mm512_set1_epi64(7);
  const __m512i valid = _mm512_sub_epi64(_mm512_sllv_epi64(one, n), one);
  __m512i exists = _mm512_setzero_si512();
  for (int k = 0; k < kVerts; ++k)
    exists = _mm512_mask_or_epi64(exists, B.has[k], exists, _mm512_slli_epi64(valid, static_cast<unsigned>(8 * k)));
  NB = _mm512_and_si512(NB, exists);
  NA = _mm512_and_si512(NA, exists);
  const __m512d big = _mm512_set1_pd(overlap_rules::kTameCoordinate), nbig = _mm512_set1_pd(-overlap_rules::kTameCoordinate);
  const __mmask8 tame = _mm512_cmp_pd_mask(A.lo_x, nbig, _CMP_GT_OQ) & _mm512_cmp_pd_mask(A.hi_x, big, _CMP_LT_OQ) &
                        _mm512_cmp_pd_mask(A.lo_y, nbig, _CMP_GT_OQ) & _mm512_cmp_pd_mask(A.hi_y, big, _CMP_LT_OQ) &
                        _mm512_cmp_pd_mask(B.lo_x, nbig, _CMP_GT_OQ) & _mm512_cmp_pd_mask(B.hi_x, big, _CMP_LT_OQ) &
                        _mm512_cmp_pd_mask(B.lo_y, nbig, _CMP_GT_OQ) & _mm512_cmp_pd_mask(B.hi_y, big, _CMP_LT_OQ);
  const __m512d z = _mm512_setzero_pd();
  const __mmask8 zero = _mm512_cmp_pd_mask(tiny, z, _CMP_EQ_OQ) | static_cast<__mmask8>(~tame) | odd;

  // Crossing matrix xm (bit 8k + i: b's edge k crosses a's edge i), as in two_crossings.
  const __m512i byte = _mm512_set1_epi64(0xff);
  const __m512i nm1 = _mm512_sub_epi64(n, one);
  __m512i xm = _mm512_setzero_si512();
  __mmask8 all_beyond = 0xff;  // lanes where each edge of b lies beyond one of a's edge lines
  for (int k = 0; k < kVerts; ++k) {
    const __m512i sk = _mm512_set1_epi64(8 * k);
    const __mmask8 wrap = (k + 1 < kVerts) ? static_cast<__mmask8>(~B.has[k + 1]) : __mmask8(0xff);
    const __m512i sl = _mm512_maskz_mov_epi64(static_cast<__mmask8>(~wrap), _mm512_set1_epi64(8 * (k + 1)));
    const __m512i nbk = _mm512_and_si512(_mm512_srlv_epi64(NB, sk), byte);
    const __m512i nbl = _mm512_and_si512(_mm512_srlv_epi64(NB, sl), byte);
    const __m512i nak = _mm512_and_si512(_mm512_srlv_epi64(NA, sk), byte);
    const __m512i cb = _mm512_xor_si512(nbk, nbl);
    all_beyond &= static_cast<__mmask8>(_mm512_test_epi64_mask(nbk, nbl) | ~B.has[k]);
    const __m512i rot = _mm512_or_si512(_mm512_srli_epi64(nak, 1), _mm512_sllv_epi64(nak, nm1));
    const __m512i ca = _mm512_and_si512(_mm512_xor_si512(nak, rot), valid);
    xm = _mm512_mask_or_epi64(xm, B.has[k], xm, _mm512_sllv_epi64(_mm512_and_si512(cb, ca), sk));
  }
  const __m512i rest = _mm512_and_si512(xm, _mm512_sub_epi64(xm, one));
  const __m512i rest2 = _mm512_and_si512(rest, _mm512_sub_epi64(rest, one));
  const __mmask8 no_crossing = _mm512_cmpeq_epi64_mask(xm, _mm512_setzero_si512());
  const __mmask8 not_two = no_crossing | _mm512_cmpeq_epi64_mask(rest, _mm512_setzero_si512()) |
                           _mm512_cmpneq_epi64_mask(rest2, _mm512_setzero_si512());
  const __m512i q0 = lowest_bit(xm), q1 = lowest_bit(rest);
  const __m512i e0 = _mm512_and_si512(_mm512_srlv_epi64(NB, q0), one);
  const __m512i e1 = _mm512_and_si512(_mm512_srlv_epi64(NB, q1), one);
  const __mmask8 first_enters = _mm512_cmpeq_epi64_mask(e0, one);
  const __m512i qe = _mm512_mask_blend_epi64(first_enters, q1, q0), ql = _mm512_mask_blend_epi64(first_enters, q0, q1);
  const __m512i okv = _mm512_and_si512(
      _mm512_and_si512(_mm512_xor_si512(e0, e1), _mm512_andnot_si512(_mm512_srlv_epi64(NA, qe), one)),
      _mm512_srlv_epi64(NA, ql));
  const __mmask8 not_ok = _mm512_cmpeq_epi64_mask(_mm512_and_si512(okv, one), _mm512_setzero_si512());
  // Boxes that overlap around polygons that do not (8 % of the step's candidates): no
  // crossing, so two_crossings hands the pair to chains_core. There, when each edge of b
  // has both end points beyond a common edge line of a (the line may differ per edge),
  // no edge of b is whole or crossing, so nothing of b's boundary is inside a, and the
  // first vertex of a outside an edge line of b (NA != 0) makes it return false before
  // writing anything: the lane's result is Overlap{} without overlap, as for boxes
  // apart. Lanes where b might be inside a, or a inside b, stay general.
  const __mmask8 separate =
      static_cast<__mmask8>(~apart & ~zero & no_crossing & all_beyond & _mm512_test_epi64_mask(NA, NA));
  __mmask8 general = static_cast<__mmask8>(~apart & ~separate & (zero | not_two | not_ok));
  __mmask8 live = static_cast<__mmask8>(~apart & ~separate & ~general);

  unsigned left = general;
  if (live != 0) {
    // Crossing points on b's edges k1 (entering) and k2 (leaving).
    const __m512i k1 = _mm512_srli_epi64(qe, 3), i1 = _mm512_and_si512(qe, seven);
    const __m512i k2 = _mm512_srli_epi64(ql, 3), i2 = _mm512_and_si512(ql, seven);
    const __m512i l1 = next_index(k1, m), l2 = next_index(k2, m), j2 = next_index(i2, n);
    const double* dbr = &db[0][0];
    const __m512d d1 = pick(dbr, qe, lane, live);
    const __m512d d1n = pick(dbr, _mm512_add_epi64(_mm512_slli_epi64(l1, 3), i1), lane, live);
    const __m512d d2 = pick(dbr, ql, lane, live);
    const __m512d d2n = pick(dbr, _mm512_add_epi64(_mm512_slli_epi64(l2, 3), i2), lane, live);
    const __m512d t1 = _mm512_maskz_div_pd(live, d1, _mm512_sub_pd(d1, d1n));
    const __m512d t2 = _mm512_maskz_div_pd(live, d2, _mm512_sub_pd(d2, d2n));
    // Per-lane vertex data straight from the [vertex][lane] registers' memory.
    const auto rows = [](const __m512d* v) { return reinterpret_cast<const double*>(v); };
    const __m512d bxk1 = pick(rows(B.x), k1, lane, live), byk1 = pick(rows(B.y), k1, lane, live);
    const __m512d bxk2 = pick(rows(B.x), k2, lane, live), byk2 = pick(rows(B.y), k2, lane, live);
    const __m512d p1x = _mm512_add_pd(bxk1, _mm512_mul_pd(t1, pick(rows(B.ex), k1, lane, live)));
    const __m512d p1y = _mm512_add_pd(byk1, _mm512_mul_pd(t1, pick(rows(B.ey), k1, lane, live)));
    const __m512d p2x = _mm512_add_pd(bxk2, _mm512_mul_pd(t2, pick(rows(B.ex), k2, lane, live)));
    const __m512d p2y = _mm512_add_pd(byk2, _mm512_mul_pd(t2, pick(rows(B.ey), k2, lane, live)));

    // Overlap boundary: P1, b[k1+1..k2], P2, a[i2+1..i1], P1 (Green's theorem).
    const G3v g1 = piece8(p1x, p1y, pick(rows(B.x), l1, lane, live), pick(rows(B.y), l1, lane, live));
    const G3v gb = chain8(B, m, mmax, k1, k2);
    const G3v g2 = piece8(bxk2, byk2, p2x, p2y);
    const G3v g3 = piece8(p2x, p2y, pick(rows(A.x), j2, lane, live), pick(rows(A.y), j2, lane, live));
    const G3v ga = chain8(A, n, nmax, i2, i1);
    const G3v g4 = piece8(pick(rows(A.x), i1, lane, live), pick(rows(A.y), i1, lane, live), p1x, p1y);
    const __m512d a2 = sum6(g1.a, gb.a, g2.a, g3.a, ga.a, g4.a);
    const __m512d cx = sum6(g1.x, gb.x, g2.x, g3.x, ga.x, g4.x);
    const __m512d cy = sum6(g1.y, gb.y, g2.y, g3.y, ga.y, g4.y);

    const __m512d area = _mm512_mul_pd(_mm512_set1_pd(0.5), a2);
    const __m512d wa = _mm512_sub_pd(A.hi_x, A.lo_x), ha = _mm512_sub_pd(A.hi_y, A.lo_y);
    const __m512d wb = _mm512_sub_pd(B.hi_x, B.lo_x), hb = _mm512_sub_pd(B.hi_y, B.lo_y);
    const __m512d size = _mm512_min_pd(_mm512_max_pd(wa, ha), _mm512_max_pd(wb, hb));
    const __m512d touch = _mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(overlap_rules::kTouchAreaRel), size), size);
    const __mmask8 real = _mm512_cmp_pd_mask(area, touch, _CMP_GT_OQ) &
                          _mm512_cmp_pd_mask(_mm512_sub_pd(area, area), z, _CMP_EQ_OQ);  // finite
    const __m512d box = _mm512_min_pd(_mm512_mul_pd(wa, ha), _mm512_mul_pd(wb, hb));
    const __mmask8 too_big =
        _mm512_cmp_pd_mask(area, _mm512_mul_pd(box, _mm512_set1_pd(overlap_rules::kBoxSlack)), _CMP_GT_OQ);
    // finish(): the contact line S = p2 - p1, its length and the normal (S rotated by -90 deg).
    const __m512d sx = _mm512_sub_pd(p2x, p1x), sy = _mm512_sub_pd(p2y, p1y);
    const __m512d s2 = _mm512_add_pd(_mm512_mul_pd(sx, sx), _mm512_mul_pd(sy, sy));
    const __mmask8 long_chord = _mm512_cmp_pd_mask(
        s2, _mm512_mul_pd(_mm512_set1_pd(kContactLengthFloor * kContactLengthFloor), area), _CMP_GE_OQ);
    const __mmask8 done = live & real & static_cast<__mmask8>(~too_big) & long_chord;
    left |= static_cast<unsigned>(live & real & static_cast<__mmask8>(~done));
    // Divisions and the root only where the scalar code reaches them (no spurious flags).
    const __m512d inv3 = _mm512_maskz_div_pd(done, _mm512_set1_pd(1.0), _mm512_mul_pd(_mm512_set1_pd(3.0), a2));
    const __m512d len = _mm512_maskz_sqrt_pd(done, s2);
    const __m512d inv = _mm512_maskz_div_pd(done, _mm512_set1_pd(1.0), len);
    // The results of lane l are row l of these 14 vectors in Overlap's field order
    // (crossings = 2 as a 64-bit integer, covering its padding): two transposes give
    // each lane's Overlap as 64 + 48 contiguous bytes.
    __m512d res[16] = {area,
                       _mm512_add_pd(ox, _mm512_mul_pd(cx, inv3)),
                       _mm512_add_pd(oy, _mm512_mul_pd(cy, inv3)),
                       _mm512_add_pd(ox, p1x),
                       _mm512_add_pd(oy, p1y),
                       _mm512_add_pd(ox, p2x),
                       _mm512_add_pd(oy, p2y),
                       _mm512_mul_pd(sy, inv),
                       _mm512_mul_pd(simd::negate(sx), inv),
                       len,
                       _mm512_castsi512_pd(_mm512_set1_epi64(2)),
                       _mm512_mul_pd(area, inv),
                       sx,
                       sy,
                       z,
                       z};
    simd::transpose8(res);
    simd::transpose8(res + 8);
    for (int l = 0; l < kLanes; ++l) {
      if (!((done >> l) & 1u)) continue;
      double* o = reinterpret_cast<double*>(out[l]);
      _mm512_storeu_pd(o, res[l]);
      _mm512_mask_storeu_pd(o + 8, 0x3f, res[8 + l]);
      *hit[l] = true;
    }
    live = done;
  }
  // Apart, separate, touching: no overlap (Overlap{} as intersect_convex leaves it).
  for (int l = 0; l < kLanes; ++l)
    if (!(((live | left) >> l) & 1u)) {
      *out[l] = Overlap{};
      *hit[l] = false;
    }
  return left;
}

#undef POLYDEM_BATCH_TARGET
#pragma GCC diagnostic pop

}  // namespace
#endif

namespace detail {
void set_overlap_batch_vbmi2(bool allowed) {
#if defined(__x86_64__) && defined(__GNUC__)
  g_use_vbmi2 = allowed && g_cpu_vbmi2;
#else
  (void)allowed;
#endif
}
}  // namespace detail

std::size_t intersect_convex_batch(std::span<const OverlapQuery> q, Overlap* out, bool* hit) {
  std::size_t k = 0, settled = 0;
#if defined(__x86_64__) && defined(__GNUC__)
  if (g_cpu_batch && detail::overlap_simd_level() >= 2) {
    // Eight-lane passes over the pairs with 3..8 vertices each; others, and the tail
    // that does not fill eight lanes, go to intersect_convex.
    OverlapQuery lanes[kLanes];
    Overlap* lane_out[kLanes];
    bool* lane_hit[kLanes];
    int filled = 0;
    const auto flush = [&] {
      const unsigned left = batch8(lanes, lane_out, lane_hit);
      for (int l = 0; l < filled; ++l) {
        const std::size_t p = static_cast<std::size_t>(lane_out[l] - out);
        if ((left >> l) & 1u)
          hit[p] = intersect_convex(q[p].a, q[p].b, out[p]);
        else
          ++settled;
      }
      filled = 0;
    };
    for (; k < q.size(); ++k) {
      const std::size_t n = q[k].a.size(), m = q[k].b.size();
      if (n < 3 || m < 3 || n > kVerts || m > kVerts) {
        hit[k] = intersect_convex(q[k].a, q[k].b, out[k]);
        continue;
      }
      lanes[filled] = q[k];
      lane_out[filled] = out + k;
      lane_hit[filled++] = hit + k;
      if (filled == kLanes) flush();
    }
    if (filled > 0) {
      // Pad the last pass with copies of its first pair. They write the first pair's own
      // result to its own slot again (the lanes are independent: the same bits), so no
      // scratch results need to be formed, nor zeroed (a memset of ~1 % of the step).
      for (int l = filled; l < kLanes; ++l) {
        lanes[l] = lanes[0];
        lane_out[l] = lane_out[0];
        lane_hit[l] = lane_hit[0];
      }
      flush();
    }
    return settled;
  }
#endif
  for (; k < q.size(); ++k) hit[k] = intersect_convex(q[k].a, q[k].b, out[k]);
  return settled;
}

}  // namespace polydem
