// Overlap of eight polygon pairs per pass (intersect_convex_batch; docs/performance.md,
// "Eight pairs per pass").
//
// intersect_convex spends most of its time in dependency chains that are short in work
// and long in latency: the crossing search (bit tricks on the side masks), two divisions
// for the crossing points, the Green sums and the square root of the contact line. One
// pair at a time, the core waits on each. Here every AVX-512 lane holds a different pair
// and runs the two-crossing path of overlap.cpp (two_crossings, and its many-crossings
// branch for four or more) step for step: the same IEEE operations on the same operands
// in the same order (no FMA: -ffp-contract=off), so each lane's result has the bits the
// scalar kernel gives. The lanes also settle the pairs whose boxes overlap but whose
// polygons are plainly apart (the scalar rules give no overlap for them, see
// `separate`). A lane whose pair leaves these cases (containment, a round-off tie in the
// crossings, a vertex exactly on an edge line, a short chord, more than 8 vertices) is
// recomputed by intersect_convex itself: there is one rule book, and the batch only runs
// its commonest chapters faster.
//
// Layout: lane l = pair l. Vertex i of polygon a of every pair is one register
// (ax[i], ay[i]), filled by transposing the eight pairs' vertex arrays (8x8 blocks of
// doubles), not by gathers. The side matrices are reduced to their sign bits as they are
// formed; the few vertices and side values a lane needs later (at its crossings) are
// picked from the vertex registers by per-lane indices with trees of blends (select_row)
// and the side values formed again, not gathered from stored matrices.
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

constexpr int kLanes = 8;                                       // pairs per pass
constexpr int kVerts = overlap_rules::kTwoCrossingMaxVertices;  // as two_crossings in overlap.cpp
static_assert(kVerts == 8, "a polygon's vertices are the eight lanes of one register");
static_assert(fits_overlap_lanes(kVerts, kVerts) && !fits_overlap_lanes(kVerts + 1, 3), "the lanes' vertex counts");

const bool g_cpu_batch =
    __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512bw");
const bool g_cpu_vbmi2 = g_cpu_batch && __builtin_cpu_supports("avx512vbmi2");
bool g_use_vbmi2 = g_cpu_vbmi2;  // detail::set_overlap_batch_vbmi2

// GCC 12 warns about the intentionally undefined source operands inside its own AVX-512
// intrinsics (-Wuninitialized false positive) and about the ABI of vector arguments of
// the always-inline helpers; neither applies.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wpsabi"

#define POLYDEM_BATCH_TARGET __attribute__((target("avx512f,avx512cd,avx512bw"), always_inline)) inline

// The lane results are stored as Overlap's fields in this order (see batch8's end).
static_assert(offsetof(Overlap, area) == 0 && offsetof(Overlap, centroid) == 8 && offsetof(Overlap, normal) == 24 &&
              offsetof(Overlap, depth) == 40 && offsetof(Overlap, length) == 48 && offsetof(Overlap, crossings) == 56 &&
              sizeof(int) == 4 && offsetof(Overlap, p1) == 64 && offsetof(Overlap, p2) == 80 &&
              offsetof(Overlap, chord) == 96 && sizeof(Overlap) == 112 && sizeof(Vec2) == 16);

// V vertex registers per polygon: V = kVerts for the pairs that fit the lanes, kWideVerts
// for the wide pairs (has_wide_hints), which take only the walk (batch_wide).
// The wide polygons' rows past the lanes' largest vertex count (rounded up to four) are
// not formed: their loops run to `rows` (V for the narrow lanes, a constant there).
template <int V>
struct PolyV {
  __m512d x[V], y[V], ex[V], ey[V];  // relative to the pair's origin
  __mmask8 has[V];                   // lanes whose polygon has vertex i
  __mmask8 nan;                      // lanes with a NaN coordinate
  __m512d lo_x, hi_x, lo_y, hi_y;
  int rows = V;  // rows formed (the wide polygons' rows past them are not)
};

constexpr int kWideVerts = static_cast<int>(kWideHintMaxVertices);
static_assert(kWideVerts == 2 * kVerts, "a wide polygon's vertices are two registers' lanes (select_row)");
using Poly8 = PolyV<kVerts>;
using PolyW = PolyV<kWideVerts>;

// One polygon per lane, its coordinates as loaded, transposed: lo[2i] = x of vertex i,
// lo[2i+1] = y (i < 4), hi the same for vertices 4..7. (Polygon a's lo[0], lo[1] are the
// pairs' origin.)
struct Raw8 {
  __m512d lo[8], hi[8];
};
POLYDEM_BATCH_TARGET void raw8(const double* const* src, const std::int64_t* count, Raw8& r) {
  for (int l = 0; l < kLanes; ++l) {
    const int k = static_cast<int>(count[l]);
    const __mmask8 mlo = static_cast<__mmask8>(k >= 4 ? 0xff : (1u << (2 * k)) - 1u);
    const __mmask8 mhi = static_cast<__mmask8>(k > 4 ? (1u << (2 * (k - 4))) - 1u : 0u);
    r.lo[l] = _mm512_maskz_loadu_pd(mlo, src[l]);
    // (The pointer to doubles 8.. is formed only where the polygon has them.)
    r.hi[l] = k > 4 ? _mm512_maskz_loadu_pd(mhi, src[l] + 8) : _mm512_setzero_pd();
  }
  simd::transpose8(r.lo);
  simd::transpose8(r.hi);
}
// raw8 for the wide polygons, in blocks of four vertices (blk[b] as lo for vertices
// 4b..4b+3) up to `rows`, without branches (the wide lanes' counts vary lane by lane, and
// mispredicted branches took a fifth of the pass): a block past a polygon loads nothing
// (mask 0) from its last block's address.
struct RawW {
  __m512d blk[kWideVerts / 4][8];
};
POLYDEM_BATCH_TARGET void raw_wide(const double* const* src, const std::int64_t* count, int rows, RawW& r) {
  static constexpr std::uint8_t kDoubles[5] = {0x00, 0x03, 0x0f, 0x3f, 0xff};
  for (int l = 0; l < kLanes; ++l) {
    const int k = static_cast<int>(count[l]);
    for (int b = 0; b < rows / 4; ++b)
      r.blk[b][l] = _mm512_maskz_loadu_pd(kDoubles[std::clamp(k - 4 * b, 0, 4)], src[l] + 8 * std::min(b, (k - 1) / 4));
  }
  for (int b = 0; b < rows / 4; ++b) simd::transpose8(r.blk[b]);
}

// Vertices of one polygon per lane, shifted to the lane's origin (ox, oy), edge vectors
// e_i = v_{i+1} - v_i of the shifted values (cyclic at the lane's own vertex count) and
// the bounding box: the values load() / get512 of overlap.cpp give.
POLYDEM_BATCH_TARGET void load8(const Raw8& r, __m512i cnt, __m512d ox, __m512d oy, Poly8& p) {
  const __m512d* lo = r.lo;
  const __m512d* hi = r.hi;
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

// load8 for the wide polygons (batch_wide), over their `rows` in loops kept rolled: their
// rows live in memory anyway (sixteen of four vectors do not fit the registers), and
// unrolled they cost more in instructions than the walk's arithmetic. Lanes past a
// polygon's count are masked (has) instead of filled with vertex 0: inside and the box
// skip them. The box takes the vertices in load()'s order, so it has its bits.
POLYDEM_BATCH_TARGET void load_wide(const RawW& r, __m512i cnt, __m512d ox, __m512d oy, PolyW& p) {
  const int rows = p.rows;
  const __m512d x0 = _mm512_sub_pd(r.blk[0][0], ox), y0 = _mm512_sub_pd(r.blk[0][1], oy);
  p.x[0] = x0;
  p.y[0] = y0;
  __mmask8 nan = _mm512_cmp_pd_mask(x0, y0, _CMP_UNORD_Q);
  __m512d lo_x = x0, hi_x = x0, lo_y = y0, hi_y = y0, px = x0, py = y0;
  // Row i, and the edge from row i - 1 to it (to vertex 0 in the lanes past their count).
#pragma GCC unroll 1
  for (int i = 1; i < rows; ++i) {
    const __m512d x = _mm512_sub_pd(r.blk[i / 4][2 * (i % 4)], ox);
    const __m512d y = _mm512_sub_pd(r.blk[i / 4][2 * (i % 4) + 1], oy);
    const __mmask8 has = _mm512_cmpgt_epi64_mask(cnt, _mm512_set1_epi64(i));
    p.x[i] = x;
    p.y[i] = y;
    p.has[i] = has;
    nan |= _mm512_mask_cmp_pd_mask(has, x, y, _CMP_UNORD_Q);
    p.ex[i - 1] = _mm512_sub_pd(_mm512_mask_blend_pd(has, x0, x), px);
    p.ey[i - 1] = _mm512_sub_pd(_mm512_mask_blend_pd(has, y0, y), py);
    lo_x = _mm512_mask_min_pd(lo_x, has, lo_x, x);
    hi_x = _mm512_mask_max_pd(hi_x, has, hi_x, x);
    lo_y = _mm512_mask_min_pd(lo_y, has, lo_y, y);
    hi_y = _mm512_mask_max_pd(hi_y, has, hi_y, y);
    px = x;
    py = y;
  }
  p.ex[rows - 1] = _mm512_sub_pd(x0, px);
  p.ey[rows - 1] = _mm512_sub_pd(y0, py);
  p.has[0] = 0xff;
  p.nan = nan;
  p.lo_x = lo_x, p.hi_x = hi_x, p.lo_y = lo_y, p.hi_y = hi_y;
}

struct G3v {
  __m512d a, x, y;
};

// Green terms of the piece u -> v (overlap.cpp, piece()).
POLYDEM_BATCH_TARGET G3v piece8(__m512d ux, __m512d uy, __m512d vx, __m512d vy) {
  const __m512d c = _mm512_sub_pd(_mm512_mul_pd(ux, vy), _mm512_mul_pd(uy, vx));
  return {c, _mm512_mul_pd(_mm512_add_pd(ux, vx), c), _mm512_mul_pd(_mm512_add_pd(uy, vy), c)};
}

// s += t in the lanes of k (the sums of the pieces of one kind, in many_crossings' order).
POLYDEM_BATCH_TARGET void add_masked(G3v& s, __mmask8 k, const G3v& t) {
  s.a = _mm512_mask_add_pd(s.a, k, s.a, t.a);
  s.x = _mm512_mask_add_pd(s.x, k, s.x, t.x);
  s.y = _mm512_mask_add_pd(s.y, k, s.y, t.y);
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

// chain_masks of overlap.cpp per lane: the edges strictly between `from` and `to` with
// weight +1 (pos), or edge `from` with weight -1 (neg) when from == to.
struct Weights {
  __m512i pos, neg;
};
POLYDEM_BATCH_TARGET Weights chain_masks8(__m512i n, __m512i from, __m512i to) {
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
  return {_mm512_maskz_mov_epi64(static_cast<__mmask8>(~same), rot),
          _mm512_maskz_mov_epi64(same, _mm512_sllv_epi64(one, from))};
}

// Vertex i's term of chain_sum, weighted by w (+0 where the weight is 0, and for
// vertices >= nmax, which no lane has).
POLYDEM_BATCH_TARGET G3v term8(const Poly8& p, int nmax, Weights w, int i) {
  const __m512d z = _mm512_setzero_pd();
  if (i >= nmax) return {z, z, z};
  const __m512i bit = _mm512_set1_epi64(std::int64_t(1) << i);
  const __mmask8 mp = _mm512_test_epi64_mask(w.pos, bit), mn = _mm512_test_epi64_mask(w.neg, bit);
  const __m512d c = _mm512_sub_pd(_mm512_mul_pd(p.x[i], p.ey[i]), _mm512_mul_pd(p.y[i], p.ex[i]));
  const __m512d mx = _mm512_mul_pd(_mm512_add_pd(_mm512_add_pd(p.x[i], p.x[i]), p.ex[i]), c);
  const __m512d my = _mm512_mul_pd(_mm512_add_pd(_mm512_add_pd(p.y[i], p.y[i]), p.ey[i]), c);
  return {_mm512_mask_sub_pd(_mm512_maskz_mov_pd(mp, c), mn, z, c),
          _mm512_mask_sub_pd(_mm512_maskz_mov_pd(mp, mx), mn, z, mx),
          _mm512_mask_sub_pd(_mm512_maskz_mov_pd(mp, my), mn, z, my)};
}
POLYDEM_BATCH_TARGET G3v add8(const G3v& u, const G3v& v) {
  return {_mm512_add_pd(u.a, v.a), _mm512_add_pd(u.x, v.x), _mm512_add_pd(u.y, v.y)};
}

// chain_sum of overlap.cpp per lane: the vertex terms in the fixed tree
// ((l0 + l4) + (l2 + l6)) + ((l1 + l5) + (l3 + l7)), formed in registers (an array of
// terms zeroed past nmax became memset calls, and every live register spilled around them).
POLYDEM_BATCH_TARGET G3v chain8(const Poly8& p, int nmax, Weights w) {
  const G3v l0 = term8(p, nmax, w, 0), l1 = term8(p, nmax, w, 1), l2 = term8(p, nmax, w, 2), l3 = term8(p, nmax, w, 3);
  const G3v l4 = term8(p, nmax, w, 4), l5 = term8(p, nmax, w, 5), l6 = term8(p, nmax, w, 6), l7 = term8(p, nmax, w, 7);
  return add8(add8(add8(l0, l4), add8(l2, l6)), add8(add8(l1, l5), add8(l3, l7)));
}

// The topology of lanes with four or more crossings (many_crossings of overlap.cpp, whose
// checks and weights these are, lane by lane): the entering and leaving crossing bits,
// the edge weights of both polygons, and the lanes whose topology does not check out.
struct Many {
  __m512i xe, xl;
  Weights wb, wa;
  __mmask8 bad;
};

// Lane l's eight bits of a byte mask (bit 8l + k of k): the value of the lane's row k.
POLYDEM_BATCH_TARGET __m512i byte_bits(__mmask64 k) {
  return _mm512_cvtepu8_epi64(_mm_cvtsi64_si128(static_cast<long long>(_cvtmask64_u64(k))));
}
// column_bits of overlap.cpp: OR of each lane's eight bytes, and the lanes where some
// column has two bits.
POLYDEM_BATCH_TARGET __m512i column_bits8(__m512i x, __m512i& dup) {
  __m512i y = _mm512_or_si512(x, _mm512_srli_epi64(x, 32));
  __m512i d = _mm512_and_si512(x, _mm512_srli_epi64(x, 32));
  d = _mm512_or_si512(d, _mm512_and_si512(_mm512_and_si512(y, _mm512_srli_epi64(y, 16)), _mm512_set1_epi64(0xffff)));
  y = _mm512_or_si512(y, _mm512_srli_epi64(y, 16));
  d = _mm512_or_si512(d, _mm512_and_si512(_mm512_and_si512(y, _mm512_srli_epi64(y, 8)), _mm512_set1_epi64(0xff)));
  y = _mm512_or_si512(y, _mm512_srli_epi64(y, 8));
  dup = _mm512_or_si512(dup, d);
  return _mm512_and_si512(y, _mm512_set1_epi64(0xff));
}
// rotate_down of overlap.cpp: bit k of the result is bit k + 1 of s (cyclic in cnt bits).
POLYDEM_BATCH_TARGET __m512i rotate_down8(__m512i s, __m512i cnt) {
  const __m512i one = _mm512_set1_epi64(1);
  return _mm512_or_si512(_mm512_srli_epi64(s, 1),
                         _mm512_sllv_epi64(_mm512_and_si512(s, one), _mm512_sub_epi64(cnt, one)));
}
// The state checks of many_crossings along one polygon of cnt vertices: s = its vertices
// inside the other polygon, in / out = its edges where it enters / leaves the other (an
// edge with both is entered first). Nonzero where they fail.
POLYDEM_BATCH_TARGET __m512i state_errors(__m512i s, __m512i out, __m512i in, __m512i cnt) {
  const __m512i t1 = _mm512_and_si512(in, s);                           // entering from inside
  const __m512i t2 = _mm512_andnot_si512(_mm512_or_si512(in, s), out);  // leaving alone, from outside
  const __m512i t3 = _mm512_xor_si512(rotate_down8(s, cnt), _mm512_xor_si512(s, _mm512_xor_si512(out, in)));
  return _mm512_or_si512(_mm512_or_si512(t1, t2), t3);
}

// col_na: column_bits8 of NA (bit i: a's vertex i is outside some edge line of b);
// alln: the mask of a's n vertices, (1 << n) - 1 (batch8's `valid`).
POLYDEM_BATCH_TARGET Many many_topology(__m512i xm, __m512i NB, __m512i NA, __m512i col_na, __m512i alln, __m512i n,
                                        __m512i m) {
  const __m512i one = _mm512_set1_epi64(1), ones8 = _mm512_set1_epi8(1);
  Many r;
  r.xe = _mm512_and_si512(xm, NB);
  r.xl = _mm512_andnot_si512(NB, xm);
  __mmask8 bad = _mm512_test_epi64_mask(r.xe, NA) | _mm512_test_epi64_mask(r.xl, _mm512_andnot_si512(NA, r.xl));
  // At most one E and one L crossing on each edge of b (a row) and of a (a column).
  const __mmask64 rows2 = _mm512_test_epi8_mask(r.xe, _mm512_sub_epi8(r.xe, ones8)) |
                          _mm512_test_epi8_mask(r.xl, _mm512_sub_epi8(r.xl, ones8));
  const __m512i rows2v = byte_bits(rows2);
  __m512i dup = rows2v;
  const __m512i eb = byte_bits(_mm512_test_epi8_mask(r.xe, r.xe)), lb = byte_bits(_mm512_test_epi8_mask(r.xl, r.xl));
  const __m512i allm = _mm512_sub_epi64(_mm512_sllv_epi64(one, m), one);
  const __m512i sb = _mm512_andnot_si512(byte_bits(_mm512_test_epi8_mask(NB, NB)), allm);
  const __m512i ea = column_bits8(r.xe, dup), la = column_bits8(r.xl, dup);
  const __m512i sa = _mm512_andnot_si512(col_na, alln);
  // b enters a at E (out -> in along b), a enters b at L.
  const __m512i err = _mm512_or_si512(_mm512_or_si512(dup, state_errors(sb, lb, eb, m)), state_errors(sa, ea, la, n));
  bad |= _mm512_test_epi64_mask(err, err);
  r.wb = {_mm512_andnot_si512(_mm512_or_si512(eb, lb), sb), _mm512_and_si512(eb, lb)};
  r.wa = {_mm512_andnot_si512(_mm512_or_si512(ea, la), sa), _mm512_and_si512(ea, la)};
  r.bad = bad;
  return r;
}

// Index of the lowest set bit (x != 0; 63 for x == 0: such a lane is not live, and every
// use of the result below is masked by `live`).
POLYDEM_BATCH_TARGET __m512i lowest_bit(__m512i x) {
  const __m512i iso = _mm512_and_si512(x, _mm512_sub_epi64(_mm512_setzero_si512(), x));
  return _mm512_and_si512(_mm512_sub_epi64(_mm512_set1_epi64(63), _mm512_lzcnt_epi64(iso)), _mm512_set1_epi64(63));
}

// Row k[lane] of eight rows of lanes, per lane (lanes of k beyond 7 are not used): a tree
// of blends on the bits of k. The vertex data of one lane is a column of the Poly8
// registers, so this replaces a gather (slower on the CPUs this runs on).
struct Sel {
  __mmask8 b0, b1, b2;
};
POLYDEM_BATCH_TARGET Sel sel_of(__m512i k) {
  return {_mm512_test_epi64_mask(k, _mm512_set1_epi64(1)), _mm512_test_epi64_mask(k, _mm512_set1_epi64(2)),
          _mm512_test_epi64_mask(k, _mm512_set1_epi64(4))};
}
POLYDEM_BATCH_TARGET __m512d select8(const __m512d* r, Sel s) {
  const __m512d r01 = _mm512_mask_blend_pd(s.b0, r[0], r[1]), r23 = _mm512_mask_blend_pd(s.b0, r[2], r[3]);
  const __m512d r45 = _mm512_mask_blend_pd(s.b0, r[4], r[5]), r67 = _mm512_mask_blend_pd(s.b0, r[6], r[7]);
  return _mm512_mask_blend_pd(s.b2, _mm512_mask_blend_pd(s.b1, r01, r23), _mm512_mask_blend_pd(s.b1, r45, r67));
}
// Row k[lane] of the V rows: select8's blends for the narrow rows (registers); for the wide
// ones, which are in memory, one gather (double l of row k is at 8 k + l). A lane whose k
// is past its polygon (a lane not tried: its hint names no vertex of it) reads a row of
// the array that may not have been formed; its values reach no result (certify's masks).
template <int V>
POLYDEM_BATCH_TARGET __m512d select_row(const __m512d* r, __m512i k, Sel s) {
  if constexpr (V == kVerts) {
    return select8(r, s);
  } else {
    const __m512i row = _mm512_and_si512(k, _mm512_set1_epi64(V - 1));
    const __m512i at = _mm512_add_epi64(_mm512_slli_epi64(row, 3), _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0));
    return _mm512_i64gather_pd(at, reinterpret_cast<const double*>(r), 8);
  }
}

// The crossing of bit q = 8k + i of the crossing matrix, in the lanes of `live`: on b's
// edge k from b_k to b_l, through a's edge i, at P = b_k + t e_k with
// t = db[k][i] / (db[k][i] - db[l][i]) (two_crossings' formula), and its boundary
// pieces: if b enters a there, P -> b_l (b's) and a_i -> P (a's); if it leaves,
// b_k -> P and P -> a_{i+1}.
struct Crossing {
  __m512i k, i;
  __m512d px, py;
  G3v enter_b, enter_a, leave_b, leave_a;
  __m512d bx, by, blx, bly, bex, bey;  // b_k, b_l, e_k (Poly8's values)
  __m512d ax, ay, ajx, ajy, aex, aey;  // a_i, a_j, e_i
  // The side matrices' entries of the crossing (side_matrix8's bits): b_k and b_l with
  // respect to a's edge line i (db, dbn), a_i and a_j with respect to b's edge line k
  // (da, dan). Only certify reads them; elsewhere the compiler drops them.
  __m512d db, dbn, da, dan;
};
// The crossing point and its pieces from c's vertices and side values, divided only in
// the lanes of `live`.
POLYDEM_BATCH_TARGET void crossing_point8(Crossing& c, __mmask8 live) {
  const __m512d t = _mm512_maskz_div_pd(live, c.db, _mm512_sub_pd(c.db, c.dbn));
  c.px = _mm512_add_pd(c.bx, _mm512_mul_pd(t, c.bex));
  c.py = _mm512_add_pd(c.by, _mm512_mul_pd(t, c.bey));
  c.enter_b = piece8(c.px, c.py, c.blx, c.bly);
  c.enter_a = piece8(c.ax, c.ay, c.px, c.py);
  c.leave_b = piece8(c.bx, c.by, c.px, c.py);
  c.leave_a = piece8(c.px, c.py, c.ajx, c.ajy);
}
// The crossing's vertices and side values (no point yet): b's edge k through a's edge i.
template <int V>
POLYDEM_BATCH_TARGET Crossing crossing_sides(const PolyV<V>& A, const PolyV<V>& B, __m512i n, __m512i m, __m512i k,
                                             __m512i i) {
  Crossing c;
  c.k = k;
  c.i = i;
  const __m512i l = next_index(c.k, m), j = next_index(c.i, n);
  const Sel sk = sel_of(c.k), sl = sel_of(l), si = sel_of(c.i), sj = sel_of(j);
  const __m512d bx = select_row<V>(B.x, c.k, sk), by = select_row<V>(B.y, c.k, sk);
  const __m512d blx = select_row<V>(B.x, l, sl), bly = select_row<V>(B.y, l, sl);
  const __m512d ax = select_row<V>(A.x, c.i, si), ay = select_row<V>(A.y, c.i, si);
  const __m512d ajx = select_row<V>(A.x, j, sj), ajy = select_row<V>(A.y, j, sj);
  // The edge vectors as load8 and load_wide formed them (e_k = v_l - v_k of the same values): two
  // subtractions instead of two more blend trees.
  const __m512d bex = _mm512_sub_pd(blx, bx), bey = _mm512_sub_pd(bly, by);
  const __m512d aex = _mm512_sub_pd(ajx, ax), aey = _mm512_sub_pd(ajy, ay);
  // db[k][i] and db[l][i] formed again as side_matrix8 forms them (the same bits): cheaper
  // than storing the whole matrix to gather two entries from it.
  const __m512d d = _mm512_sub_pd(_mm512_mul_pd(aey, _mm512_sub_pd(ax, bx)), _mm512_mul_pd(aex, _mm512_sub_pd(ay, by)));
  const __m512d dn =
      _mm512_sub_pd(_mm512_mul_pd(aey, _mm512_sub_pd(ax, blx)), _mm512_mul_pd(aex, _mm512_sub_pd(ay, bly)));
  c.bx = bx, c.by = by, c.blx = blx, c.bly = bly, c.bex = bex, c.bey = bey;
  c.ax = ax, c.ay = ay, c.ajx = ajx, c.ajy = ajy, c.aex = aex, c.aey = aey;
  c.db = d;
  c.dbn = dn;
  c.da = _mm512_sub_pd(_mm512_mul_pd(bex, _mm512_sub_pd(ay, by)), _mm512_mul_pd(bey, _mm512_sub_pd(ax, bx)));
  c.dan = _mm512_sub_pd(_mm512_mul_pd(bex, _mm512_sub_pd(ajy, by)), _mm512_mul_pd(bey, _mm512_sub_pd(ajx, bx)));
  return c;
}
// Of bit q = 8k + i of the crossing matrix.
POLYDEM_BATCH_TARGET Crossing crossing_sides8(const Poly8& A, const Poly8& B, __m512i n, __m512i m, __m512i q) {
  return crossing_sides<kVerts>(A, B, n, m, _mm512_srli_epi64(q, 3), _mm512_and_si512(q, _mm512_set1_epi64(7)));
}
POLYDEM_BATCH_TARGET Crossing crossing8(const Poly8& A, const Poly8& B, __m512i n, __m512i m, __mmask8 live,
                                        __m512i q) {
  Crossing c = crossing_sides8(A, B, n, m, q);
  crossing_point8(c, live);
  return c;
}

// chain8 of a chain from `from` to `to` (chain_masks8) that weights at most one edge:
// from == to (edge `from`, weight -1: neg), `to` two on from `from` (edge from + 1, +1:
// pos) or next to it (none); chain1_fits8 gives those lanes. chain8's tree then adds +0 to
// that one term (or to +0), and term + 0 is its sum bit for bit (-0 becomes +0 either
// way), so chain1_8 gives chain8's bits from one term instead of eight, and from the two
// crossings' own vertices instead of blend trees. In the step's packings nearly every
// chain has at most two vertices, hence at most one such edge.
POLYDEM_BATCH_TARGET __mmask8 chain1_fits8(__m512i cnt, __m512i from, __m512i to) {
  const __m512i f1 = next_index(from, cnt);
  return _mm512_cmpeq_epi64_mask(from, to) | _mm512_cmpeq_epi64_mask(to, f1) |
         _mm512_cmpeq_epi64_mask(to, next_index(f1, cnt));
}
// chain8 of the chain from `from` to `to` where chain1_fits8 holds: in the lanes where
// from == to, edge `from` (its vertex v, edge vector e) with weight -1; where to is two on,
// edge from + 1, from vertex u to vertex w (e = w - u, as load8 and load_wide form it), with +1.
POLYDEM_BATCH_TARGET G3v chain1_8(__m512i cnt, __m512i from, __m512i to, __m512d vx, __m512d vy, __m512d evx,
                                  __m512d evy, __m512d ux, __m512d uy, __m512d wx, __m512d wy) {
  const __m512d z = _mm512_setzero_pd();
  const __mmask8 neg = _mm512_cmpeq_epi64_mask(from, to);
  const __mmask8 pos =
      static_cast<__mmask8>(~neg & _mm512_cmpeq_epi64_mask(to, next_index(next_index(from, cnt), cnt)));
  const __m512d x = _mm512_mask_blend_pd(neg, ux, vx), y = _mm512_mask_blend_pd(neg, uy, vy);
  const __m512d ex = _mm512_mask_blend_pd(neg, _mm512_sub_pd(wx, ux), evx);
  const __m512d ey = _mm512_mask_blend_pd(neg, _mm512_sub_pd(wy, uy), evy);
  // term8's operations.
  const __m512d c = _mm512_sub_pd(_mm512_mul_pd(x, ey), _mm512_mul_pd(y, ex));
  const __m512d mx = _mm512_mul_pd(_mm512_add_pd(_mm512_add_pd(x, x), ex), c);
  const __m512d my = _mm512_mul_pd(_mm512_add_pd(_mm512_add_pd(y, y), ey), c);
  return {_mm512_add_pd(_mm512_mask_sub_pd(_mm512_maskz_mov_pd(pos, c), neg, z, c), z),
          _mm512_add_pd(_mm512_mask_sub_pd(_mm512_maskz_mov_pd(pos, mx), neg, z, mx), z),
          _mm512_add_pd(_mm512_mask_sub_pd(_mm512_maskz_mov_pd(pos, my), neg, z, my), z)};
}
// (to - from) mod cnt.
POLYDEM_BATCH_TARGET __m512i cyclic8(__m512i to, __m512i from, __m512i cnt) {
  const __m512i d = _mm512_sub_epi64(to, from);
  return _mm512_mask_add_epi64(d, _mm512_cmplt_epi64_mask(d, _mm512_setzero_si512()), d, cnt);
}

// The lanes of `on` where vertex (px, py) lies strictly inside every edge line of Q, with
// side_matrix8's entries: vb if the vertex is b's, va if it is a's. Over all eight rows for
// the narrow lanes (a lane with fewer vertices repeats vertex 0 and edge 0 past its count,
// load8, so its entries there repeat edge 0's and need no mask); over the formed rows,
// masked by the lanes' counts, for the wide ones (load_wide). The least entry is exact in
// any order. (No NaN: the lanes are tame.)
template <bool kPIsB>
POLYDEM_BATCH_TARGET __m512d side_entry(__m512d qx, __m512d qy, __m512d qex, __m512d qey, __m512d px, __m512d py) {
  const __m512d dx = kPIsB ? _mm512_sub_pd(qx, px) : _mm512_sub_pd(px, qx);
  const __m512d dy = kPIsB ? _mm512_sub_pd(qy, py) : _mm512_sub_pd(py, qy);
  return kPIsB ? _mm512_sub_pd(_mm512_mul_pd(qey, dx), _mm512_mul_pd(qex, dy))
               : _mm512_sub_pd(_mm512_mul_pd(qex, dy), _mm512_mul_pd(qey, dx));
}
template <bool kPIsB, int V>
POLYDEM_BATCH_TARGET __mmask8 inside(const PolyV<V>& Q, __m512d px, __m512d py, __mmask8 on) {
  const __m512d z = _mm512_setzero_pd();
  if constexpr (V == kVerts) {
    __m512d least[2];
    for (int e = 0; e < kVerts; ++e) {
      const __m512d side = side_entry<kPIsB>(Q.x[e], Q.y[e], Q.ex[e], Q.ey[e], px, py);
      least[e & 1] = e < 2 ? side : _mm512_min_pd(least[e & 1], side);
    }
    return _mm512_mask_cmp_pd_mask(on, _mm512_min_pd(least[0], least[1]), z, _CMP_GT_OQ);
  } else {
    __m512d least = side_entry<kPIsB>(Q.x[0], Q.y[0], Q.ex[0], Q.ey[0], px, py);
#pragma GCC unroll 1
    for (int e = 1; e < Q.rows; ++e)
      least = _mm512_mask_min_pd(least, Q.has[e], least, side_entry<kPIsB>(Q.x[e], Q.y[e], Q.ex[e], Q.ey[e], px, py));
    return _mm512_mask_cmp_pd_mask(on, least, z, _CMP_GT_OQ);
  }
}

// The walk from the last step's crossings (docs/geometry.md, "The last step's crossings").
// In the lanes of `try_`, the pair's hint names the entering crossing (k1, i1) (b's edge
// k1 through a's edge i1) and the leaving one (k2, i2) of the pair's previous step.
// Returns the lanes where they certify: both crossings with
// strict signs (the entries two_crossings' check reads), chains of at most two vertices,
// b's vertices k1 + 1 .. k2 strictly inside every edge line of a and a's vertices
// i2 + 1 .. i1 strictly inside every edge line of b. Then the overlap's boundary is P1,
// b[k1+1..k2], P2, a[i2+1..i1]: each of its arcs lies in both polygons, so the closed
// curve lies on the boundary of the convex intersection, and a closed curve on a closed
// convex curve is all of it. c1, c2 are the two crossings (crossing8, lanes of try_).
template <int V>
POLYDEM_BATCH_TARGET __mmask8 certify(const PolyV<V>& A, const PolyV<V>& B, __m512i n, __m512i m, __mmask8 try_,
                                      __m512i k1, __m512i i1, __m512i k2, __m512i i2, Crossing& c1, Crossing& c2) {
  const __m512d z = _mm512_setzero_pd();
  // The chains: b's of (k2 - k1) mod m vertices from k1 + 1, a's of (i1 - i2) mod n from
  // i2 + 1; at most two each (decided first: deep overlaps need no crossing formed).
  const __m512i two = _mm512_set1_epi64(2), zero = _mm512_setzero_si512();
  const __m512i lb = cyclic8(k2, k1, m);
  const __m512i la = cyclic8(i1, i2, n);
  try_ &= _mm512_cmple_epi64_mask(lb, two) & _mm512_cmple_epi64_mask(la, two);
  if (try_ == 0) return 0;
  // (No division yet: a lane without the crossings' signs may have db == dbn, and the
  // scalar walk divides only after its checks.)
  c1 = crossing_sides<V>(A, B, n, m, k1, i1);
  c2 = crossing_sides<V>(A, B, n, m, k2, i2);
  // Entering: b_k1 outside a's edge line i1, b_l1 inside it; a_i1 inside b's edge line
  // k1, a_j1 outside it. Leaving: the other way round.
  __mmask8 ok = try_ & _mm512_cmp_pd_mask(c1.db, z, _CMP_LT_OQ) & _mm512_cmp_pd_mask(c1.dbn, z, _CMP_GT_OQ) &
                _mm512_cmp_pd_mask(c1.da, z, _CMP_GT_OQ) & _mm512_cmp_pd_mask(c1.dan, z, _CMP_LT_OQ) &
                _mm512_cmp_pd_mask(c2.db, z, _CMP_GT_OQ) & _mm512_cmp_pd_mask(c2.dbn, z, _CMP_LT_OQ) &
                _mm512_cmp_pd_mask(c2.da, z, _CMP_LT_OQ) & _mm512_cmp_pd_mask(c2.dan, z, _CMP_GT_OQ);
  if (ok == 0) return 0;
  crossing_point8(c1, ok);
  crossing_point8(c2, ok);
  // The chains' vertices: b_l of c1 and b_k of c2, a_j of c2 and a_i of c1 (one vertex
  // twice where a chain has one).
  const __mmask8 hb = _mm512_cmpgt_epi64_mask(lb, zero), ha = _mm512_cmpgt_epi64_mask(la, zero);
  const __mmask8 bad =
      static_cast<__mmask8>((hb & ~(inside<true>(A, c1.blx, c1.bly, ok) & inside<true>(A, c2.bx, c2.by, ok))) |
                            (ha & ~(inside<false>(B, c2.ajx, c2.ajy, ok) & inside<false>(B, c1.ax, c1.ay, ok))));
  return static_cast<__mmask8>(ok & ~bad);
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
#define POLYDEM_SIDE_MATRIX8(NAME, TARGET, SHIFT_IN)                                                             \
  __attribute__((target(TARGET))) void NAME(const Poly8& A, const Poly8& B, int nmax, int mmax, SideBits& out) { \
    __m512i NB = _mm512_setzero_si512(), NA = _mm512_setzero_si512();                                            \
    __m512d tiny = _mm512_set1_pd(1.0);                                                                          \
    const __m128i skip = _mm_cvtsi32_si128(kVerts - nmax);                                                       \
    for (int k = mmax - 1; k >= 0; --k) {                                                                        \
      NB = _mm512_sll_epi64(NB, skip);                                                                           \
      NA = _mm512_sll_epi64(NA, skip);                                                                           \
      const __m512d bx = B.x[k], by = B.y[k], bex = B.ex[k], bey = B.ey[k];                                      \
      for (int i = nmax - 1; i >= 0; --i) {                                                                      \
        const __m512d dx = _mm512_sub_pd(A.x[i], bx);                                                            \
        const __m512d dy = _mm512_sub_pd(A.y[i], by);                                                            \
        const __m512d vb = _mm512_sub_pd(_mm512_mul_pd(A.ey[i], dx), _mm512_mul_pd(A.ex[i], dy));                \
        const __m512d va = _mm512_sub_pd(_mm512_mul_pd(bex, dy), _mm512_mul_pd(bey, dx));                        \
        tiny = _mm512_min_pd(tiny, _mm512_abs_pd(_mm512_mul_pd(vb, va)));                                        \
        NB = SHIFT_IN(NB, _mm512_castpd_si512(vb));                                                              \
        NA = SHIFT_IN(NA, _mm512_castpd_si512(va));                                                              \
      }                                                                                                          \
    }                                                                                                            \
    out.nb = NB;                                                                                                 \
    out.na = NA;                                                                                                 \
    out.tiny = tiny;                                                                                             \
  }
// acc << 1 | sign bit of v: three instructions on AVX-512F, one with VBMI2's double shift.
#define POLYDEM_SHIFT_IN_F(acc, v) _mm512_or_si512(_mm512_add_epi64(acc, acc), _mm512_srli_epi64(v, 63))
#define POLYDEM_SHIFT_IN_VBMI2(acc, v) _mm512_shldi_epi64(acc, v, 1)
POLYDEM_SIDE_MATRIX8(side_matrix8, "avx512f,avx512cd,avx512bw", POLYDEM_SHIFT_IN_F)
POLYDEM_SIDE_MATRIX8(side_matrix8_vbmi2, "avx512f,avx512cd,avx512bw,avx512vbmi2", POLYDEM_SHIFT_IN_VBMI2)
#undef POLYDEM_SIDE_MATRIX8
#undef POLYDEM_SHIFT_IN_F
#undef POLYDEM_SHIFT_IN_VBMI2

template <int V>
POLYDEM_BATCH_TARGET unsigned finish_lanes(const PolyV<V>& A, const PolyV<V>& B, __m512i n, __m512i m, int nmax,
                                           int mmax, __m512d ox, __m512d oy, Overlap* const* out, bool* const* hit,
                                           std::uint16_t* const* hint_out, __mmask8 live, __mmask8 general,
                                           __mmask8 many, __m512i qe, __m512i ql, const Crossing* pre1,
                                           const Crossing* pre2, const Many& mc, bool line_ends);

// The eight pairs' vertex counts (also as vectors, and their largest) and vertex arrays.
struct LaneInputs {
  std::int64_t na[kLanes], nb[kLanes];
  const double* pa[kLanes];
  const double* pb[kLanes];
  __m512i n, m;
  int nmax = 0, mmax = 0;
};
POLYDEM_BATCH_TARGET void lane_inputs(const OverlapQuery* const* q, LaneInputs& in) {
  for (int l = 0; l < kLanes; ++l) {
    in.na[l] = static_cast<std::int64_t>(q[l]->a.size());
    in.nb[l] = static_cast<std::int64_t>(q[l]->b.size());
    in.pa[l] = &q[l]->a[0].x;
    in.pb[l] = &q[l]->b[0].x;
  }
  // (Formed in registers: a vector load of the scalar stores just made would wait for
  // them to reach the cache, as no store forwards to a load wider than itself.)
  const std::int64_t* na = in.na;
  const std::int64_t* nb = in.nb;
  in.n = _mm512_set_epi64(na[7], na[6], na[5], na[4], na[3], na[2], na[1], na[0]);
  in.m = _mm512_set_epi64(nb[7], nb[6], nb[5], nb[4], nb[3], nb[2], nb[1], nb[0]);
  for (int l = 0; l < kLanes; ++l) {
    in.nmax = std::max(in.nmax, static_cast<int>(na[l]));
    in.mmax = std::max(in.mmax, static_cast<int>(nb[l]));
  }
}

// The eight wide pairs' polygons in the lanes (batch8 forms its own the same way): vertex
// counts n, m (the largest nmax, mmax), the local origin o = a[0] of each pair
// (overlap.cpp: for round-off), and the polygons.
struct LanesW {
  LaneInputs in;
  __m512d ox, oy;
  PolyW A, B;
};
POLYDEM_BATCH_TARGET void fill_wide(const OverlapQuery* const* q, LanesW& L) {
  LaneInputs& in = L.in;
  lane_inputs(q, in);
  // (The rows up to the largest count, rounded up to four.)
  const int rows = (std::max(in.nmax, in.mmax) + 3) / 4 * 4;
  L.A.rows = L.B.rows = rows;
  RawW ra, rb;
  raw_wide(in.pa, in.na, rows, ra);
  raw_wide(in.pb, in.nb, rows, rb);
  L.ox = ra.blk[0][0];
  L.oy = ra.blk[0][1];
  load_wide(ra, in.n, L.ox, L.oy, L.A);
  load_wide(rb, in.m, L.ox, L.oy, L.B);
}

// The lanes with a NaN coordinate (`odd`: intersect_convex decides them whole), the lanes
// whose coordinates keep every product finite (`tame`, kTameCoordinate) and those whose
// bounding boxes are apart (decided before anything else, as in two_crossings).
struct Screen {
  __mmask8 odd, tame, boxes_apart;
};
template <int V>
POLYDEM_BATCH_TARGET Screen screen_lanes(const PolyV<V>& A, const PolyV<V>& B) {
  const __m512d big = _mm512_set1_pd(overlap_rules::kTameCoordinate),
                nbig = _mm512_set1_pd(-overlap_rules::kTameCoordinate);
  Screen s;
  s.odd = A.nan | B.nan;
  s.tame = _mm512_cmp_pd_mask(A.lo_x, nbig, _CMP_GT_OQ) & _mm512_cmp_pd_mask(A.hi_x, big, _CMP_LT_OQ) &
           _mm512_cmp_pd_mask(A.lo_y, nbig, _CMP_GT_OQ) & _mm512_cmp_pd_mask(A.hi_y, big, _CMP_LT_OQ) &
           _mm512_cmp_pd_mask(B.lo_x, nbig, _CMP_GT_OQ) & _mm512_cmp_pd_mask(B.hi_x, big, _CMP_LT_OQ) &
           _mm512_cmp_pd_mask(B.lo_y, nbig, _CMP_GT_OQ) & _mm512_cmp_pd_mask(B.hi_y, big, _CMP_LT_OQ);
  s.boxes_apart = _mm512_cmp_pd_mask(A.hi_x, B.lo_x, _CMP_LE_OQ) | _mm512_cmp_pd_mask(B.hi_x, A.lo_x, _CMP_LE_OQ) |
                  _mm512_cmp_pd_mask(A.hi_y, B.lo_y, _CMP_LE_OQ) | _mm512_cmp_pd_mask(B.hi_y, A.lo_y, _CMP_LE_OQ);
  return s;
}

// Eight pairs (all with 3..8 vertices). Writes *out[l], *hit[l] of the lanes it settles
// (straight into the caller's arrays) and returns the mask of the lanes left to
// intersect_convex.
__attribute__((target("avx512f,avx512cd,avx512bw"))) unsigned batch8(const OverlapQuery* const* q, Overlap* const* out,
                                                                     bool* const* hit, const std::uint16_t* hint_in,
                                                                     std::uint16_t* const* hint_out, bool line_ends) {
  LaneInputs in;
  lane_inputs(q, in);
  const __m512i n = in.n, m = in.m;
  const int nmax = in.nmax, mmax = in.mmax;
  Raw8 ra, rb;
  raw8(in.pa, in.na, ra);
  raw8(in.pb, in.nb, rb);
  // Local origin o = a[0] of each pair (overlap.cpp: for round-off).
  const __m512d ox = ra.lo[0], oy = ra.lo[1];
  Poly8 A, B;
  load8(ra, n, ox, oy, A);
  load8(rb, m, ox, oy, B);
  const Screen sc = screen_lanes(A, B);
  const __mmask8 odd = sc.odd, tame = sc.tame, boxes_apart = sc.boxes_apart;
  const __m512i one = _mm512_set1_epi64(1);

  // The lanes whose last step's crossings certify (certify) take them, whatever the side
  // matrices would hold elsewhere; when every lane does, the pass forms no matrices.
  const __m512i hint = _mm512_set_epi64(hint_in[7], hint_in[6], hint_in[5], hint_in[4], hint_in[3], hint_in[2],
                                        hint_in[1], hint_in[0]);
  const __m512i hqe = _mm512_and_si512(hint, _mm512_set1_epi64(63));
  const __m512i hql = _mm512_and_si512(_mm512_srli_epi64(hint, 6), _mm512_set1_epi64(63));
  // (Boxes apart come first, as in two_crossings.)
  const __mmask8 hinted = static_cast<__mmask8>(_mm512_test_epi64_mask(hint, _mm512_set1_epi64(kOverlapHintValid)) &
                                                ~odd & tame & ~boxes_apart) &
                          _mm512_cmplt_epi64_mask(_mm512_srli_epi64(hqe, 3), m) &
                          _mm512_cmplt_epi64_mask(_mm512_srli_epi64(hql, 3), m) &
                          _mm512_cmplt_epi64_mask(_mm512_and_si512(hqe, _mm512_set1_epi64(7)), n) &
                          _mm512_cmplt_epi64_mask(_mm512_and_si512(hql, _mm512_set1_epi64(7)), n);
  Crossing w1, w2;  // (not zeroed: a 4 KiB clear per pass, which took 9 % of the kernel)
  const __m512i seven = _mm512_set1_epi64(7);
  const __mmask8 cert = hinted ? certify(A, B, n, m, hinted, _mm512_srli_epi64(hqe, 3), _mm512_and_si512(hqe, seven),
                                         _mm512_srli_epi64(hql, 3), _mm512_and_si512(hql, seven), w1, w2)
                               : __mmask8(0);
  Many mc;  // (read only in the lanes of `many`, which a walk has none of)
  if (cert == 0xff)
    return finish_lanes(A, B, n, m, nmax, mmax, ox, oy, out, hit, hint_out, cert, 0, 0, hqe, hql, &w1, &w2, mc,
                        line_ends);

  // Bounding boxes apart: no overlap (decided before anything else, as in two_crossings).
  // A lane with a NaN coordinate goes to intersect_convex whole, before this test.
  const __mmask8 apart = static_cast<__mmask8>(~odd & ~cert & boxes_apart);

  // Side matrices (side_matrix8) and their violation bits, cleared where no entry exists.
  SideBits sb;
  (g_use_vbmi2 ? side_matrix8_vbmi2 : side_matrix8)(A, B, nmax, mmax, sb);
  __m512i NB = sb.nb, NA = sb.na;
  const __m512d tiny = sb.tiny;
  // Bits of the entries that exist (k < m, i < n).
  const __m512i valid = _mm512_sub_epi64(_mm512_sllv_epi64(one, n), one);
  // (valid in every byte, rows k < m: the bytes of a lane are the rows of the matrices.)
  __m512i valid_b = _mm512_or_si512(valid, _mm512_slli_epi64(valid, 8));
  valid_b = _mm512_or_si512(valid_b, _mm512_slli_epi64(valid_b, 16));
  valid_b = _mm512_or_si512(valid_b, _mm512_slli_epi64(valid_b, 32));
  const __m512i rows = _mm512_sub_epi64(_mm512_sllv_epi64(one, _mm512_slli_epi64(m, 3)), one);  // bytes k < m
  const __m512i exists = _mm512_and_si512(valid_b, rows);
  NB = _mm512_and_si512(NB, exists);
  NA = _mm512_and_si512(NA, exists);
  const __m512d z = _mm512_setzero_pd();
  const __mmask8 zero =
      static_cast<__mmask8>((_mm512_cmp_pd_mask(tiny, z, _CMP_EQ_OQ) | static_cast<__mmask8>(~tame) | odd) & ~cert);

  // Crossing matrix xm (bit 8k + i: b's edge k crosses a's edge i), as in two_crossings,
  // all rows k at once as the bytes of a lane: row k of NB against row k + 1 (row 0 for
  // the last, k = m - 1), and row k of NA against itself turned by one vertex of a.
  const __m512i ones_b = _mm512_set1_epi64(0x0101010101010101), low7_b = _mm512_set1_epi64(0x7f7f7f7f7f7f7f7f);
  const __m512i nb_next = _mm512_or_si512(
      _mm512_srli_epi64(NB, 8),
      _mm512_sllv_epi64(_mm512_and_si512(NB, _mm512_set1_epi64(0xff)), _mm512_slli_epi64(_mm512_sub_epi64(m, one), 3)));
  const __m512i na_turned = _mm512_or_si512(_mm512_and_si512(_mm512_srli_epi64(NA, 1), low7_b),
                                            _mm512_sllv_epi64(_mm512_and_si512(NA, ones_b), _mm512_sub_epi64(n, one)));
  const __m512i cb = _mm512_xor_si512(NB, nb_next);                               // lines i crossed by b's edge k
  const __m512i ca = _mm512_and_si512(_mm512_xor_si512(NA, na_turned), valid_b);  // a's edges i crossing line k
  const __m512i xm = _mm512_and_si512(_mm512_and_si512(cb, ca), rows);
  // Lanes where each edge k of b has both end points beyond one edge line of a.
  const __m512i beyond = _mm512_movm_epi8(_mm512_test_epi8_mask(NB, nb_next));
  const __mmask8 all_beyond = _mm512_cmpeq_epi64_mask(
      _mm512_or_si512(beyond, _mm512_andnot_si512(rows, _mm512_set1_epi64(-1))), _mm512_set1_epi64(-1));
  const __m512i rest = _mm512_and_si512(xm, _mm512_sub_epi64(xm, one));
  const __m512i rest2 = _mm512_and_si512(rest, _mm512_sub_epi64(rest, one));
  const __mmask8 no_crossing = _mm512_cmpeq_epi64_mask(xm, _mm512_setzero_si512());
  const __mmask8 below_two = no_crossing | _mm512_cmpeq_epi64_mask(rest, _mm512_setzero_si512());
  const __mmask8 many =
      static_cast<__mmask8>(~cert & _mm512_cmpneq_epi64_mask(rest2, _mm512_setzero_si512()));  // three or more
  const __m512i q0 = lowest_bit(xm), q1 = lowest_bit(rest);
  const __m512i e0 = _mm512_and_si512(_mm512_srlv_epi64(NB, q0), one);
  const __m512i e1 = _mm512_and_si512(_mm512_srlv_epi64(NB, q1), one);
  const __mmask8 first_enters = _mm512_cmpeq_epi64_mask(e0, one);
  __m512i qe = _mm512_mask_blend_epi64(first_enters, q1, q0), ql = _mm512_mask_blend_epi64(first_enters, q0, q1);
  const __m512i okv = _mm512_and_si512(
      _mm512_and_si512(_mm512_xor_si512(e0, e1), _mm512_andnot_si512(_mm512_srlv_epi64(NA, qe), one)),
      _mm512_srlv_epi64(NA, ql));
  // Two crossings: one enters, one leaves, a's signs agree (two_crossings' check).
  const __mmask8 not_ok =
      static_cast<__mmask8>(~many & _mm512_cmpeq_epi64_mask(_mm512_and_si512(okv, one), _mm512_setzero_si512()));
  // The certified lanes take their own crossings.
  qe = _mm512_mask_blend_epi64(cert, qe, hqe);
  ql = _mm512_mask_blend_epi64(cert, ql, hql);
  // More: many_crossings' checks; its first E and L crossings take the places of P1, P2.
  // Bit i: a's vertex i is outside some edge line of b (`separate` below and the many-
  // crossings states).
  __m512i unused_dup = _mm512_setzero_si512();
  const __m512i col_na = column_bits8(NA, unused_dup);
  mc = Many{};
  mc.bad = many;
  const bool any_many = (many & ~apart & ~zero) != 0;
  if (any_many) {
    mc = many_topology(xm, NB, NA, col_na, valid, n, m);
    mc.bad &= many;
    qe = _mm512_mask_blend_epi64(many, qe, lowest_bit(mc.xe));
    ql = _mm512_mask_blend_epi64(many, ql, lowest_bit(mc.xl));
  }
  // Boxes that overlap around polygons that do not (8 % of the step's candidates): no
  // crossing, so two_crossings hands the pair to chains_core. There, when each edge of b
  // has both end points beyond a common edge line of a (the line may differ per edge),
  // no edge of b is whole or crossing, so nothing of b's boundary is inside a, and with
  // every vertex of a outside an edge line of b (no column of NA empty) it returns false
  // before writing anything: the lane's result is Overlap{} without overlap, as for boxes
  // apart. Lanes where b might be inside a, or a inside b (or, at a round-off tie, some
  // vertices of a inside b and some not: chains_core asks the robust path), stay general.
  const __mmask8 a_outside = _mm512_cmpeq_epi64_mask(col_na, valid);
  const __mmask8 separate = static_cast<__mmask8>(~cert & ~apart & ~zero & no_crossing & all_beyond & a_outside);
  const __mmask8 general =
      static_cast<__mmask8>(~cert & ~apart & ~separate & (zero | below_two | not_ok | mc.bad));
  const __mmask8 live = static_cast<__mmask8>(~apart & ~separate & ~general);
  return finish_lanes(A, B, n, m, nmax, mmax, ox, oy, out, hit, hint_out, live, general, many, qe, ql, nullptr, nullptr,
                      mc, line_ends);
}

// Eight wide pairs (has_wide_hints), each with a hint: the walk from their last crossings
// in sixteen-vertex lanes, as intersect_chains of overlap.cpp takes it (docs/geometry.md,
// "Wide pairs"); the lanes where it does not certify (or the area is implausible, or the
// chord short) are left to intersect_convex, those with boxes apart have no overlap.
// Writes and returns as batch8.
__attribute__((target("avx512f,avx512cd,avx512bw"))) unsigned batch_wide(const OverlapQuery* const* q,
                                                                         Overlap* const* out, bool* const* hit,
                                                                         const std::uint16_t* hint_in,
                                                                         std::uint16_t* const* hint_out,
                                                                         bool line_ends) {
  LanesW L;
  fill_wide(q, L);
  const __m512i n = L.in.n, m = L.in.m;
  const Screen sc = screen_lanes(L.A, L.B);
  // The wide hint (overlap.hpp): k1 | i1 << 4 | lb << 8 | la << 10, the leaving crossing at
  // k2 = (k1 + lb) mod m, i2 = (i1 - la) mod n; lb, la of 3 cannot certify.
  const __m512i hint =
      _mm512_set_epi64(hint_in[7], hint_in[6], hint_in[5], hint_in[4], hint_in[3], hint_in[2], hint_in[1], hint_in[0]);
  const __m512i low4 = _mm512_set1_epi64(15), three = _mm512_set1_epi64(3), two = _mm512_set1_epi64(2);
  const __m512i k1 = _mm512_and_si512(hint, low4), i1 = _mm512_and_si512(_mm512_srli_epi64(hint, 4), low4);
  const __m512i lb = _mm512_and_si512(_mm512_srli_epi64(hint, 8), three);
  const __m512i la = _mm512_and_si512(_mm512_srli_epi64(hint, 10), three);
  __m512i k2 = _mm512_add_epi64(k1, lb), i2 = _mm512_sub_epi64(i1, la);
  k2 = _mm512_mask_sub_epi64(k2, _mm512_cmpge_epi64_mask(k2, m), k2, m);
  i2 = _mm512_mask_add_epi64(i2, _mm512_cmplt_epi64_mask(i2, _mm512_setzero_si512()), i2, n);
  const __mmask8 hinted = static_cast<__mmask8>(_mm512_test_epi64_mask(hint, _mm512_set1_epi64(kOverlapHintValid)) &
                                                ~sc.odd & sc.tame & ~sc.boxes_apart) &
                          _mm512_cmplt_epi64_mask(k1, m) & _mm512_cmplt_epi64_mask(i1, n) &
                          _mm512_cmple_epi64_mask(lb, two) & _mm512_cmple_epi64_mask(la, two);
  Crossing w1, w2;
  const __mmask8 cert = hinted ? certify(L.A, L.B, n, m, hinted, k1, i1, k2, i2, w1, w2) : __mmask8(0);
  const __mmask8 apart = static_cast<__mmask8>(~sc.odd & ~cert & sc.boxes_apart);
  const __mmask8 general = static_cast<__mmask8>(~cert & ~apart);
  Many mc;  // (not read: no lane of `many`)
  return finish_lanes(L.A, L.B, n, m, L.in.nmax, L.in.mmax, L.ox, L.oy, out, hit, hint_out, cert, general, 0,
                      _mm512_and_si512(hint, _mm512_set1_epi64(0x0fff)), _mm512_setzero_si512(), &w1, &w2, mc,
                      line_ends);
}

// The overlaps of the `live` lanes, whose crossings qe (entering) and ql (leaving) are
// known, from two_crossings' formulas (more than two crossings: many_crossings', in the
// lanes of `many` with mc's topology); their results and hints stored. c1, c2: the two
// crossings when formed already (the walk), else null. Lanes neither live nor in
// `general` have no overlap. Returns `general` with the live lanes that need the general
// rules after all (a short chord, an implausible area).
// A crossing the caller formed (the walk's), or formed here from bit q (the wide lanes
// always have theirs).
template <int V>
POLYDEM_BATCH_TARGET Crossing given_or_formed(const PolyV<V>& A, const PolyV<V>& B, __m512i n, __m512i m, __mmask8 live,
                                              __m512i q, const Crossing* given) {
  if constexpr (V == kVerts) {
    return given ? *given : crossing8(A, B, n, m, live, q);
  } else {
    return *given;
  }
}

// The wide lanes (V = kWideVerts) come from the walk only: c1, c2 given, no lane of
// `many`, and qe holds the 12 bits of each lane's hint, which its next hint repeats.
template <int V>
POLYDEM_BATCH_TARGET unsigned finish_lanes(const PolyV<V>& A, const PolyV<V>& B, __m512i n, __m512i m, int nmax,
                                           int mmax, __m512d ox, __m512d oy, Overlap* const* out, bool* const* hit,
                                           std::uint16_t* const* hint_out, __mmask8 live, __mmask8 general,
                                           __mmask8 many, __m512i qe, __m512i ql, const Crossing* pre1,
                                           const Crossing* pre2, const Many& mc, bool line_ends) {
  constexpr bool kNarrow = V == kVerts;
  const __m512i one = _mm512_set1_epi64(1);
  const __m512d z = _mm512_setzero_pd();
  unsigned left = general;
  __m512i hints = _mm512_setzero_si512();
  if (live != 0) {
    // Crossing points P1 on b's edge k1 (entering, through a's edge i1) and P2 on k2
    // (leaving, through i2). Overlap boundary: P1, b[k1+1..k2], P2, a[i2+1..i1], P1
    // (Green's theorem); the pieces not used are dropped by the compiler.
    const Crossing c1 = given_or_formed(A, B, n, m, live, qe, pre1);
    const Crossing c2 = given_or_formed(A, B, n, m, live, ql, pre2);
    const __m512d p1x = c1.px, p1y = c1.py, p2x = c2.px, p2y = c2.py;
    G3v g1 = c1.enter_b, g2 = c2.leave_b, g3 = c2.leave_a, g4 = c1.enter_a;
    Weights w_b = chain_masks8(m, c1.k, c2.k), w_a = chain_masks8(n, c2.i, c1.i);
    // Sums of the E and the L crossing points (S = sum L - sum E) and their count.
    __m512d sex = p1x, sey = p1y, slx = p2x, sly = p2y;
    __m512i crossings = _mm512_set1_epi64(2);
    const __mmask8 more = kNarrow ? live & many : 0;
    if constexpr (kNarrow)
      if (more != 0) {
        // The lanes' further crossings, in ascending bit order as in many_crossings: E ones
        // add to g1, g4 and the E points, L ones to g2, g3 and the L points.
        w_b = {_mm512_mask_blend_epi64(more, w_b.pos, mc.wb.pos), _mm512_mask_blend_epi64(more, w_b.neg, mc.wb.neg)};
        w_a = {_mm512_mask_blend_epi64(more, w_a.pos, mc.wa.pos), _mm512_mask_blend_epi64(more, w_a.neg, mc.wa.neg)};
        // One E and one L crossing per round (their chains are independent, so they overlap),
        // in the lanes that have them.
        __m512i xe = _mm512_maskz_and_epi64(more, mc.xe, _mm512_sub_epi64(mc.xe, one));  // after the first
        __m512i xl = _mm512_maskz_and_epi64(more, mc.xl, _mm512_sub_epi64(mc.xl, one));
        for (;;) {
          const __mmask8 ke = _mm512_test_epi64_mask(xe, xe), kl = _mm512_test_epi64_mask(xl, xl);
          if ((ke | kl) == 0) break;
          const Crossing ce = crossing8(A, B, n, m, ke, lowest_bit(xe));
          const Crossing cl = crossing8(A, B, n, m, kl, lowest_bit(xl));
          xe = _mm512_and_si512(xe, _mm512_sub_epi64(xe, one));
          xl = _mm512_and_si512(xl, _mm512_sub_epi64(xl, one));
          add_masked(g1, ke, ce.enter_b);
          add_masked(g4, ke, ce.enter_a);
          sex = _mm512_mask_add_pd(sex, ke, sex, ce.px);
          sey = _mm512_mask_add_pd(sey, ke, sey, ce.py);
          add_masked(g2, kl, cl.leave_b);
          add_masked(g3, kl, cl.leave_a);
          slx = _mm512_mask_add_pd(slx, kl, slx, cl.px);
          sly = _mm512_mask_add_pd(sly, kl, sly, cl.py);
          crossings = _mm512_mask_add_epi64(crossings, ke, crossings, one);
          crossings = _mm512_mask_add_epi64(crossings, kl, crossings, one);
        }
      }
    // The chain sums: of one term each where every lane's chains allow it, else whole.
    G3v gb, ga;
    if (more == 0 && (chain1_fits8(m, c1.k, c2.k) & chain1_fits8(n, c2.i, c1.i) & live) == live) {
      // b's chain from k1 to k2: edge k1 is c1's; edge k1 + 1 runs from c1's b_l to c2's b_k.
      // a's chain from i2 to i1: edge i2 is c2's; edge i2 + 1 runs from c2's a_j to c1's a_i.
      gb = chain1_8(m, c1.k, c2.k, c1.bx, c1.by, c1.bex, c1.bey, c1.blx, c1.bly, c2.bx, c2.by);
      ga = chain1_8(n, c2.i, c1.i, c2.ax, c2.ay, c2.aex, c2.aey, c2.ajx, c2.ajy, c1.ax, c1.ay);
    } else if constexpr (kNarrow) {
      gb = chain8(B, mmax, w_b);
      ga = chain8(A, nmax, w_a);
    } else {  // (a walk's chains always weight at most one edge; the scalar kernel decides otherwise)
      gb = ga = G3v{z, z, z};
      left |= live;
      live = 0;
    }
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
    const __m512d sx = _mm512_sub_pd(slx, sex), sy = _mm512_sub_pd(sly, sey);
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
    // (crossings as a 64-bit integer, covering its padding): two transposes give
    // each lane's Overlap as 64 + 48 contiguous bytes.
    const __m512d cenx = _mm512_add_pd(ox, _mm512_mul_pd(cx, inv3));
    const __m512d ceny = _mm512_add_pd(oy, _mm512_mul_pd(cy, inv3));
    const __m512d nx = _mm512_mul_pd(sy, inv), ny = _mm512_mul_pd(simd::negate(sx), inv);
    __m512d q1x = _mm512_add_pd(ox, p1x), q1y = _mm512_add_pd(oy, p1y);
    __m512d q2x = _mm512_add_pd(ox, p2x), q2y = _mm512_add_pd(oy, p2y);
    if (more != 0) {
      // finish() with more than two crossings: a line of length L through the centroid,
      // along t = perp(normal) = (-n_y, n_x).
      const __m512d h = _mm512_mul_pd(_mm512_set1_pd(0.5), len);
      const __m512d htx = _mm512_mul_pd(h, simd::negate(ny)), hty = _mm512_mul_pd(h, nx);
      q1x = _mm512_mask_sub_pd(q1x, more, cenx, htx);
      q1y = _mm512_mask_sub_pd(q1y, more, ceny, hty);
      q2x = _mm512_mask_add_pd(q2x, more, cenx, htx);
      q2y = _mm512_mask_add_pd(q2y, more, ceny, hty);
    }
    __m512d res[16] = {
        area, cenx, ceny, nx, ny, _mm512_mul_pd(area, inv), len, _mm512_castsi512_pd(crossings), q1x, q1y, q2x,
        q2y,  sx,   sy,   z,  z};
    // (The second block, the line's end points and the chord, only for callers that read
    // them: intersect_convex_batch's line_ends.)
    simd::transpose8(res);
    if (line_ends) simd::transpose8(res + 8);
    for (int l = 0; l < kLanes; ++l) {
      if (!((done >> l) & 1u)) continue;
      double* o = reinterpret_cast<double*>(out[l]);
      _mm512_storeu_pd(o, res[l]);
      if (line_ends) _mm512_mask_storeu_pd(o + 8, 0x3f, res[8 + l]);
      *hit[l] = true;
    }
    live = done;
    // The next step's hint: the two crossings of a lane settled with exactly two.
    hints = _mm512_maskz_or_epi64(static_cast<__mmask8>(done & ~more), _mm512_set1_epi64(kOverlapHintValid),
                                  kNarrow ? _mm512_or_si512(qe, _mm512_slli_epi64(ql, 6)) : qe);
  }
  alignas(64) std::int64_t h[kLanes];
  _mm512_store_si512(h, hints);
  for (int l = 0; l < kLanes; ++l) *hint_out[l] = static_cast<std::uint16_t>(h[l]);
  // Apart, separate, touching: no overlap (Overlap{} as intersect_convex leaves it).
  for (int l = 0; l < kLanes; ++l)
    if (!(((live | left) >> l) & 1u)) {
      *out[l] = Overlap{};
      *hit[l] = false;
    }
  // batch8 returns to SSE code right after this: the vector registers' upper halves are
  // cleared here (with finish_lanes out of line, GCC left them dirty, and the SSE code after
  // ran up to three times slower).
  _mm256_zeroupper();
  return left;
}

#undef POLYDEM_BATCH_TARGET
#pragma GCC diagnostic pop

}  // namespace
#endif

namespace detail {
bool overlap_batch_lanes() {
#if defined(__x86_64__) && defined(__GNUC__)
  return g_cpu_batch && overlap_simd_level() >= 2;
#else
  return false;
#endif
}

void set_overlap_batch_vbmi2(bool allowed) {
#if defined(__x86_64__) && defined(__GNUC__)
  g_use_vbmi2 = allowed && g_cpu_vbmi2;
#else
  (void)allowed;
#endif
}
}  // namespace detail

std::size_t intersect_convex_batch(std::span<const OverlapQuery> q, Overlap* out, bool* hit, OverlapLaneCounts* counts,
                                   const std::uint16_t* hint_in, std::uint16_t* hint_out, bool line_ends) {
  std::size_t k = 0, settled = 0;
  std::uint16_t unused_hint = 0;
#if defined(__x86_64__) && defined(__GNUC__)
  if (detail::overlap_batch_lanes()) {
    // Eight-lane passes over the pairs with 3..8 vertices each, and over the wide pairs with
    // a hint (batch_wide), each kind in its own lanes (the last pass of each padded);
    // others go to intersect_convex.
    // The lanes' pairs by address: a copy would read each query back 16 bytes at a time
    // just after the caller stored it 8 bytes at a time (a wait on the stores), and the
    // array of copies was zeroed on every call.
    struct Pass {
      const OverlapQuery* lanes[kLanes];
      Overlap* out[kLanes];
      bool* hit[kLanes];
      std::uint16_t hint[kLanes];
      std::uint16_t* hint_out[kLanes];
      int filled = 0;
    };
    Pass narrow, wide;
    const auto flush = [&](Pass& s) {
      if (counts && &s == &narrow) {  // (the counts are of the narrow lanes, overlap.hpp)
        ++counts->passes;
        counts->pairs += static_cast<std::uint64_t>(s.filled);
      }
      const unsigned left = (&s == &wide) ? batch_wide(s.lanes, s.out, s.hit, s.hint, s.hint_out, line_ends)
                                          : batch8(s.lanes, s.out, s.hit, s.hint, s.hint_out, line_ends);
      for (int l = 0; l < s.filled; ++l) {
        const std::size_t p = static_cast<std::size_t>(s.out[l] - out);
        if ((left >> l) & 1u)
          hit[p] = intersect_convex(q[p].a, q[p].b, out[p], s.hint[l], *s.hint_out[l]);
        else
          ++settled;
      }
      s.filled = 0;
    };
    const auto add = [&](Pass& s, std::size_t k) {
      s.lanes[s.filled] = &q[k];
      s.out[s.filled] = out + k;
      s.hit[s.filled] = hit + k;
      s.hint[s.filled] = hint_in ? hint_in[k] : std::uint16_t{0};
      s.hint_out[s.filled++] = hint_out ? hint_out + k : &unused_hint;
      if (s.filled == kLanes) flush(s);
    };
    // Pad a last pass with copies of its first pair. They write the first pair's own
    // result to its own slot again (the lanes are independent: the same bits), so no
    // scratch results need to be formed, nor zeroed (a memset of ~1 % of the step).
    const auto last = [&](Pass& s) {
      if (s.filled == 0) return;
      for (int l = s.filled; l < kLanes; ++l) {
        s.lanes[l] = s.lanes[0];
        s.out[l] = s.out[0];
        s.hit[l] = s.hit[0];
        s.hint[l] = s.hint[0];
        s.hint_out[l] = s.hint_out[0];
      }
      flush(s);
    };
    for (; k < q.size(); ++k) {
      const std::size_t n = q[k].a.size(), m = q[k].b.size();
      const std::uint16_t h = hint_in ? hint_in[k] : std::uint16_t{0};
      if (fits_overlap_lanes(n, m))
        add(narrow, k);
      else if (has_wide_hints(n, m) && (h & kOverlapHintValid))
        add(wide, k);
      else
        hit[k] = intersect_convex(q[k].a, q[k].b, out[k], h, hint_out ? hint_out[k] : unused_hint);
    }
    last(narrow);
    // A wide pass costs about two wide pairs one by one (BM_OverlapWideOneByOneHinted
    // against BM_OverlapPolydemBatchOnWalkPairs<guessed_wide_step_pairs, true>): one or two
    // left over take intersect_convex, which gives the same bits.
    if (wide.filled <= 2) {
      for (int l = 0; l < wide.filled; ++l) {
        const std::size_t p = static_cast<std::size_t>(wide.out[l] - out);
        hit[p] = intersect_convex(q[p].a, q[p].b, out[p], wide.hint[l], *wide.hint_out[l]);
      }
      wide.filled = 0;
    }
    last(wide);
    return settled;
  }
#endif
  for (; k < q.size(); ++k)
    hit[k] = intersect_convex(q[k].a, q[k].b, out[k], hint_in ? hint_in[k] : std::uint16_t{0},
                              hint_out ? hint_out[k] : unused_hint);
  return settled;
}

}  // namespace polydem
