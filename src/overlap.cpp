// Overlap of two convex polygons (Sec. 2 of the reference paper; model.md §2;
// docs/geometry.md for the algorithm and every degenerate-case rule).
//
// Three paths with the same contract:
//  * Two-crossing path (two_crossings, tried first by intersect_convex): the common case
//    of two boundaries crossing exactly twice, branch-light (see the comment there).
//  * Fast path (intersect_chains, the general case): one side matrix (b's vertices against a's edge lines),
//    clipping of b's edges only, and assembly of the overlap boundary from the chains of
//    b inside a joined by runs of a's boundary (see the comment above intersect_convex).
//    It relies on the boundary topology, so it checks itself and hands near-tie cases
//    over to the robust path.
//  * Robust path (intersect_robust, exposed as intersect_convex_reference):
//     1. Side matrices: side of every vertex of a with respect to every edge line of b
//        and vice versa, as cross(E_k, P_i - Q_k) (exactly 0 for a vertex shared
//        bit-for-bit).
//     2. A vertex is inside the other polygon when all its sides are >= 0 (closed set).
//     3. The boundary of a ∩ b is the union of (each edge of a clipped to b) and (each
//        edge of b clipped to a). Clipping a segment against a convex polygon gives one
//        sub-segment [t0, t1]; only the violated half-planes are visited.
//     4. Area and centroid follow from Green's theorem summed over these boundary pieces
//        in any order (no need to sort them into a polygon), relative to a local origin.
//     5. The contact-line vector S is the sum of the piece vectors of each polygon: a
//        chain of consecutive pieces telescopes to its chord (end crossing - start).
#include "polydem/overlap.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include "polydem/polygon.hpp"
#include "overlap_rules.hpp"

namespace polydem {
namespace {

constexpr int N = kMaxPolygonVertices;

// Bit count without a library call: the library is built for the x86-64 baseline (no
// -mpopcnt), where the builtin popcount becomes a call to libgcc's __popcountdi2. SWAR,
// exact, the same on every path.
inline int bitcount(std::uint32_t x) {
  x = x - ((x >> 1) & 0x55555555u);
  x = (x & 0x33333333u) + ((x >> 2) & 0x33333333u);
  x = (x + (x >> 4)) & 0x0f0f0f0fu;
  return static_cast<int>((x * 0x01010101u) >> 24);
}

using overlap_rules::kTouchAreaRel;

// A pair's hint (overlap.hpp, kOverlapHintValid): entering crossing at b's edge k1 through
// a's edge i1, leaving one at (k2, i2); for a wide pair by the chains' lengths lb, la.
inline std::uint16_t narrow_hint(int k1, int i1, int k2, int i2) {
  return static_cast<std::uint16_t>(kOverlapHintValid | (8 * k1 + i1) | (8 * k2 + i2) << 6);
}
inline std::uint16_t wide_hint(int k1, int i1, int lb, int la) {
  return static_cast<std::uint16_t>(kOverlapHintValid | k1 | i1 << 4 | lb << 8 | la << 10);
}

// Vertex arrays are padded with zero edges to a multiple of four lanes, so the side loop
// below can work on two or four edges at a time; the padding lanes give side 0 and are
// masked out.
constexpr int NP = N + 4;

struct Soa {
  alignas(64) double x[NP], y[NP];    // vertices relative to the local origin
  // 64-byte aligned like x and y: the AVX-512 and AVX2 paths store whole registers here
  // (_mm512_store_pd / _mm256_store_pd need 64 / 32 bytes; UBSan caught 16).
  alignas(64) double ex[NP], ey[NP];  // edge vectors, e_i = v_{i+1} - v_i
  double lo_x, hi_x, lo_y, hi_y;
};

inline void load(std::span<const Vec2> v, Vec2 o, Soa& s, bool pad = true) {
  const int n = static_cast<int>(v.size());
#if defined(__SSE2__)
  // Vec2 is two contiguous doubles: one SSE2 register per vertex for the shift to the
  // local origin and the bounding box (min/max are exact, so this equals the scalar code).
  static_assert(sizeof(Vec2) == 2 * sizeof(double));
  const __m128d oo = _mm_set_pd(o.y, o.x);
  const __m128d p0 = _mm_sub_pd(_mm_loadu_pd(&v[0].x), oo);
  __m128d lo = p0, hi = p0, prev = p0;
  _mm_storel_pd(s.x, p0);
  _mm_storeh_pd(s.y, p0);
  // Edge vectors are formed in registers from the shifted vertices (not reloaded from the
  // arrays just written, which would stall on store forwarding), so e_i is exactly
  // v_{i+1} - v_i of the stored coordinates, as the exact-zero side test requires.
  for (int i = 1; i < n; ++i) {
    const __m128d p = _mm_sub_pd(_mm_loadu_pd(&v[i].x), oo);
    const __m128d e = _mm_sub_pd(p, prev);
    lo = _mm_min_pd(lo, p);
    hi = _mm_max_pd(hi, p);
    _mm_storel_pd(s.x + i, p);
    _mm_storeh_pd(s.y + i, p);
    _mm_storel_pd(s.ex + i - 1, e);
    _mm_storeh_pd(s.ey + i - 1, e);
    prev = p;
  }
  const __m128d e = _mm_sub_pd(p0, prev);
  _mm_storel_pd(s.ex + n - 1, e);
  _mm_storeh_pd(s.ey + n - 1, e);
  s.lo_x = _mm_cvtsd_f64(lo);
  s.lo_y = _mm_cvtsd_f64(_mm_unpackhi_pd(lo, lo));
  s.hi_x = _mm_cvtsd_f64(hi);
  s.hi_y = _mm_cvtsd_f64(_mm_unpackhi_pd(hi, hi));
#else
  double lx = INFINITY, hx = -INFINITY, ly = INFINITY, hy = -INFINITY;
  for (int i = 0; i < n; ++i) {
    s.x[i] = v[i].x - o.x;
    s.y[i] = v[i].y - o.y;
    lx = std::min(lx, s.x[i]);
    hx = std::max(hx, s.x[i]);
    ly = std::min(ly, s.y[i]);
    hy = std::max(hy, s.y[i]);
  }
  s.lo_x = lx; s.hi_x = hx; s.lo_y = ly; s.hi_y = hy;
  for (int i = 0; i + 1 < n; ++i) {
    s.ex[i] = s.x[i + 1] - s.x[i];
    s.ey[i] = s.y[i + 1] - s.y[i];
  }
  s.ex[n - 1] = s.x[0] - s.x[n - 1];
  s.ey[n - 1] = s.y[0] - s.y[n - 1];
#endif
  if (pad) {  // only needed for the polygon whose edges are the SIMD lanes (see NP)
    // Lanes n .. max(n + 4, 8) - 1, in loops of a fixed count: GCC turns the loop over
    // that range into four calls of memset, each dearer than its few stores.
    const auto zero = [&s](int i) { s.x[i] = s.y[i] = s.ex[i] = s.ey[i] = 0.0; };
    for (int k = 0; k < 4; ++k) zero(n + k);
    for (int k = 0; k < 4; ++k)
      if (n + 4 + k < 8) zero(n + 4 + k);
  }
}

// d[i][k] = cross(E_k(q), p_i - q_k): >= 0 when vertex i of p is on the inner side of
// edge k of the CCW polygon q (exactly 0 for a vertex lying bit-for-bit on that edge's
// end points). neg[i] = bit mask of the edges k of q that vertex i violates (d < 0): 0
// means vertex i is inside q (closed set). zero[i] = mask of the edges with d == 0.
// Branch-free; four edges per step with AVX2 when the CPU has it, else two with SSE2
// (x86-64 baseline). Every lane performs the same IEEE operations (separate multiply and
// subtract, no FMA), so all variants give bit-identical results.
#if defined(__x86_64__) && defined(__GNUC__)
#define POLYDEM_HAVE_AVX2_DISPATCH 1
__attribute__((target("avx2"))) void side_matrix_avx2(const Soa& p, int n, const Soa& q, int m,
                                                       double (*d)[NP], std::uint32_t* neg, std::uint32_t* zero) {
  const std::uint32_t valid = (m >= 32) ? 0xffffffffu : ((1u << m) - 1u);
  const __m256d z = _mm256_setzero_pd();
  for (int i = 0; i < n; ++i) {
    const __m256d px = _mm256_set1_pd(p.x[i]), py = _mm256_set1_pd(p.y[i]);
    std::uint32_t ng = 0, zr = 0;
    for (int k = 0; k < m; k += 4) {
      const __m256d qx = _mm256_loadu_pd(q.x + k), qy = _mm256_loadu_pd(q.y + k);
      const __m256d ex = _mm256_loadu_pd(q.ex + k), ey = _mm256_loadu_pd(q.ey + k);
      const __m256d v =
          _mm256_sub_pd(_mm256_mul_pd(ex, _mm256_sub_pd(py, qy)), _mm256_mul_pd(ey, _mm256_sub_pd(px, qx)));
      _mm256_storeu_pd(d[i] + k, v);
      ng |= static_cast<std::uint32_t>(_mm256_movemask_pd(_mm256_cmp_pd(v, z, _CMP_LT_OQ))) << k;
      zr |= static_cast<std::uint32_t>(_mm256_movemask_pd(_mm256_cmp_pd(v, z, _CMP_EQ_OQ))) << k;
    }
    neg[i] = ng & valid;
    zero[i] = zr & valid;
  }
}
bool g_has_avx2 = __builtin_cpu_supports("avx2");
#endif

inline void side_matrix(const Soa& p, int n, const Soa& q, int m, double (*d)[NP], std::uint32_t* neg,
                        std::uint32_t* zero) {
#ifdef POLYDEM_HAVE_AVX2_DISPATCH
  if (g_has_avx2) {
    side_matrix_avx2(p, n, q, m, d, neg, zero);
    return;
  }
#endif
  const std::uint32_t valid = (m >= 32) ? 0xffffffffu : ((1u << m) - 1u);
#if defined(__SSE2__)
  const __m128d z = _mm_setzero_pd();
  for (int i = 0; i < n; ++i) {
    const __m128d px = _mm_set1_pd(p.x[i]), py = _mm_set1_pd(p.y[i]);
    std::uint32_t ng = 0, zr = 0;
    for (int k = 0; k < m; k += 2) {
      const __m128d qx = _mm_load_pd(q.x + k), qy = _mm_load_pd(q.y + k);
      const __m128d ex = _mm_load_pd(q.ex + k), ey = _mm_load_pd(q.ey + k);
      const __m128d v = _mm_sub_pd(_mm_mul_pd(ex, _mm_sub_pd(py, qy)), _mm_mul_pd(ey, _mm_sub_pd(px, qx)));
      _mm_store_pd(d[i] + k, v);
      ng |= static_cast<std::uint32_t>(_mm_movemask_pd(_mm_cmplt_pd(v, z))) << k;
      zr |= static_cast<std::uint32_t>(_mm_movemask_pd(_mm_cmpeq_pd(v, z))) << k;
    }
    neg[i] = ng & valid;
    zero[i] = zr & valid;
  }
#else
  for (int i = 0; i < n; ++i) {
    std::uint32_t ng = 0, zr = 0;
    for (int k = 0; k < m; ++k) {
      const double v = q.ex[k] * (p.y[i] - q.y[k]) - q.ey[k] * (p.x[i] - q.x[k]);
      d[i][k] = v;
      ng |= static_cast<std::uint32_t>(v < 0.0) << k;
      zr |= static_cast<std::uint32_t>(v == 0.0) << k;
    }
    neg[i] = ng & valid;
    zero[i] = zr & valid;
  }
#endif
}

// Parameter range [t0, t1] of edge i -> j of p lying inside q (closed), using d = side
// matrix of p's vertices and their violation masks vi, vj. The piece is empty when
// t0 >= t1 (returned as t0 = t1 = 0). Only the half-planes violated by an end point
// constrain t: entering ones (violated at i) raise t0, leaving ones (violated at j) lower
// t1; an edge line violated at both ends empties the piece. A segment from an inside
// vertex to an outside one crosses the boundary of the convex q exactly once. The first
// violated half-plane of each end is handled without a data-dependent branch (the common
// case has at most one); further ones in a short loop.
inline void clip_edge(const double (*d)[NP], int i, int j, std::uint32_t vi, std::uint32_t vj, double& t0,
                      double& t1) {
  const int ki = std::countr_zero(vi | 0x80000000u) & 31;  // 31 is a harmless dummy lane
  const int kj = std::countr_zero(vj | 0x80000000u) & 31;
  {
    const double e0 = d[i][ki], e1 = d[j][ki];
    const double den = e0 - e1;
    const double r = e0 / (den < 0.0 ? den : -1.0);  // e0 < 0 <= e1 when selected
    t0 = (vi != 0 && r > 0.0) ? r : 0.0;
  }
  {
    const double e0 = d[i][kj], e1 = d[j][kj];
    const double den = e0 - e1;
    const double r = e0 / (den > 0.0 ? den : 1.0);  // e1 < 0 <= e0 when selected
    t1 = (vj != 0 && r < 1.0) ? r : 1.0;
  }
  for (std::uint32_t enter = vi & (vi - 1); enter; enter &= enter - 1) {
    const int k = std::countr_zero(enter);
    const double e0 = d[i][k], e1 = d[j][k];
    if (e1 >= 0.0) t0 = std::max(t0, e0 / (e0 - e1));
  }
  for (std::uint32_t leave = vj & (vj - 1); leave; leave &= leave - 1) {
    const int k = std::countr_zero(leave);
    const double e0 = d[i][k], e1 = d[j][k];
    if (e0 >= 0.0) t1 = std::min(t1, e0 / (e0 - e1));
  }
  const bool empty = (vi & vj) != 0 || !(t0 < t1);
  t0 = empty ? 0.0 : t0;
  t1 = empty ? 0.0 : t1;
}

struct Green {
  double a2 = 0.0, cx = 0.0, cy = 0.0;  // 2A, and 6A times the centroid
  double sx = 0.0, sy = 0.0;            // sum of piece vectors (chords of the chains)
  void add(double ux, double uy, double vx, double vy) {
    // Green's theorem for a boundary piece u -> v (shoelace term), Eq. for area/centroid.
    const double c = ux * vy - uy * vx;
    a2 += c;
    cx += (ux + vx) * c;
    cy += (uy + vy) * c;
    sx += vx - ux;
    sy += vy - uy;
  }
};

// Short or vanishing chord (containment, identical grains): blend in the direction
// between the grain centroids, continuously in |S|. Cold path, kept out of line.
[[gnu::noinline]] double short_chord(std::span<const Vec2> a, std::span<const Vec2> b, double area, Vec2 nv,
                                     double s2, Overlap& out) {
  const double ls = std::sqrt(s2);
  const double len = kContactLengthFloor * std::sqrt(area);
  Vec2 u = polygon_centroid(a) - polygon_centroid(b);
  const double lu = norm(u);
  u = (lu > 0.0) ? u / lu : Vec2{1.0, 0.0};
  Vec2 w = nv + (len - ls) * u;
  if (!(norm(w) > 1e-12 * len)) w = u;  // exact cancellation (measure-zero case)
  out.normal = w / norm(w);
  out.depth = area / len;  // Eq. (1)
  return len;
}

// Contact line, normal and overlap length from the overlap's area, centroid and chord sum
// S (rules in overlap.hpp and docs/geometry.md).
inline void finish(std::span<const Vec2> a, std::span<const Vec2> b, double area, Vec2 centroid, Vec2 s,
                   int crossings, Vec2 p1, Vec2 p2, Overlap& out) {
  out.area = area;
  out.centroid = centroid;
  out.crossings = crossings;
  out.chord = s;
  const Vec2 nv{s.y, -s.x};  // S rotated by -90 deg: points from b (j) into a (i)
  const double s2 = norm2(s);
  double len;
  if (s2 >= kContactLengthFloor * kContactLengthFloor * area) [[likely]] {
    // Common case: one square root and one division.
    len = std::sqrt(s2);
    const double inv = 1.0 / len;
    out.normal = nv * inv;
    out.depth = area * inv;  // Eq. (1): overlap length = area / contact line length
  } else {
    len = short_chord(a, b, area, nv, s2, out);
  }
  out.length = len;
  if (crossings == 2) {
    out.p1 = p1;
    out.p2 = p2;
  } else {
    const Vec2 t = perp(out.normal);
    out.p1 = centroid - (0.5 * len) * t;
    out.p2 = centroid + (0.5 * len) * t;
  }
}

// Robust path: clipped-edge Green sums (see the file comment). Needs both side matrices
// (O(n m)) but no boundary topology, so it cannot go wrong in near-degenerate
// configurations; the fast path below falls back to it when its consistency checks fail.
bool intersect_robust(std::span<const Vec2> a, std::span<const Vec2> b, Overlap& out) {
  out = Overlap{};
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  if (n < 3 || m < 3 || n > N || m > N) return false;

  // Local origin: keeps the Green sums at the size of the grains, not of the domain.
  const Vec2 o = a[0];
  Soa pa, pb;
  load(a, o, pa);
  load(b, o, pb);
  // Bounding boxes: cheap rejection of the many broad-phase pairs that do not overlap.
  if (pa.hi_x <= pb.lo_x || pb.hi_x <= pa.lo_x || pa.hi_y <= pb.lo_y || pb.hi_y <= pa.lo_y) return false;
  const double size = std::min(std::max(pa.hi_x - pa.lo_x, pa.hi_y - pa.lo_y),
                               std::max(pb.hi_x - pb.lo_x, pb.hi_y - pb.lo_y));

  alignas(16) double da[N][NP];  // da[i][k]: vertex i of a w.r.t. edge k of b
  alignas(16) double db[N][NP];  // db[k][i]: vertex k of b w.r.t. edge i of a
  std::uint32_t va[N], vb[N];  // violation masks (0: vertex inside the other polygon)
  std::uint32_t za[N], zb[N];  // masks of exactly-zero side values (collinearity)
  side_matrix(pa, n, pb, m, da, va, za);
  side_matrix(pb, m, pa, n, db, vb, zb);

  Green ga, gb;
  // Edges of a clipped to b. An edge of a collinear with an edge of b (both side values
  // exactly 0) is not constrained by that edge line: a shared boundary segment with the
  // same outward direction is counted here, on a's side, and dropped on b's side below.
  // Empty pieces have t0 = t1 = 0 and add exactly nothing (no branch).
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1 == n) ? 0 : i + 1;
    double t0, t1;
    clip_edge(da, i, j, va[i], va[j], t0, t1);
    const double ux = pa.x[i] + t0 * pa.ex[i], uy = pa.y[i] + t0 * pa.ey[i];
    const double vx = (t1 == 1.0) ? pa.x[j] : pa.x[i] + t1 * pa.ex[i];
    const double vy = (t1 == 1.0) ? pa.y[j] : pa.y[i] + t1 * pa.ey[i];
    ga.add(ux, uy, vx, vy);
  }

  // Edges of b clipped to a; the piece parameters are kept to find the chains.
  double bt0[N], bt1[N];
  std::uint32_t has = 0, at_start = 0, at_end = 0;  // bit k: piece k exists / t0 == 0 / t1 == 1
  for (int k = 0; k < m; ++k) {
    const int l = (k + 1 == m) ? 0 : k + 1;
    double t0, t1;
    clip_edge(db, k, l, vb[k], vb[l], t0, t1);
    // An edge of a on the same line (both side values exactly 0; grains built from one
    // tessellation, identical grains): rare, so a branch is fine here.
    if (const std::uint32_t common = zb[k] & zb[l]; common != 0 && t0 < t1) {
      const int i = std::countr_zero(common);
      // Opposite outward directions: that line separates the interiors -> touching.
      if (pa.ex[i] * pb.ex[k] + pa.ey[i] * pb.ey[k] < 0.0) return false;
      t0 = t1 = 0.0;  // same direction: already counted as a piece of a
    }
    bt0[k] = t0;
    bt1[k] = t1;
    has |= static_cast<std::uint32_t>(t0 < t1) << k;
    at_start |= static_cast<std::uint32_t>(t0 == 0.0) << k;
    at_end |= static_cast<std::uint32_t>(t1 == 1.0) << k;
    const double ux = pb.x[k] + t0 * pb.ex[k], uy = pb.y[k] + t0 * pb.ey[k];
    const double vx = (t1 == 1.0) ? pb.x[l] : pb.x[k] + t1 * pb.ex[k];
    const double vy = (t1 == 1.0) ? pb.y[l] : pb.y[k] + t1 * pb.ey[k];
    gb.add(ux, uy, vx, vy);
  }
  (void)za;

  const double a2 = ga.a2 + gb.a2;
  const double area = 0.5 * a2;
  if (!(area > kTouchAreaRel * size * size) || !std::isfinite(area)) return false;

  // Chains of b inside a: a piece starts a chain unless it continues the previous piece
  // through a common vertex of b; likewise for chain ends. Each start/end is a crossing.
  const std::uint32_t valid = (m >= 32) ? 0xffffffffu : ((1u << m) - 1u);
  at_start &= has;
  at_end &= has;
  const std::uint32_t prev_end = ((at_end << 1) | (at_end >> (m - 1))) & valid;    // bit k: piece k-1 ends at 1
  const std::uint32_t next_start = ((at_start >> 1) | (at_start << (m - 1))) & valid;  // bit k: piece k+1 starts at 0
  const std::uint32_t starts = has & ~(at_start & prev_end);
  const std::uint32_t ends = has & ~(at_end & next_start);

  // S = (S_b - S_a) / 2: both equal the chord sum (S_a = -S_b on a closed boundary); the
  // average makes the result antisymmetric under a <-> b.
  const Vec2 s{0.5 * (gb.sx - ga.sx), 0.5 * (gb.sy - ga.sy)};
  const int crossings = bitcount(starts) + bitcount(ends);
  Vec2 p1, p2;
  if (crossings == 2) {
    const int ks = std::countr_zero(starts), ke = std::countr_zero(ends);
    p1 = o + Vec2{pb.x[ks], pb.y[ks]} + bt0[ks] * Vec2{pb.ex[ks], pb.ey[ks]};
    const int le = (ke + 1 == m) ? 0 : ke + 1;
    p2 = o + ((bt1[ke] == 1.0) ? Vec2{pb.x[le], pb.y[le]}
                               : Vec2{pb.x[ke], pb.y[ke]} + bt1[ke] * Vec2{pb.ex[ke], pb.ey[ke]});
  }
  finish(a, b, area, o + Vec2{ga.cx + gb.cx, ga.cy + gb.cy} / (3.0 * a2), s, crossings, p1, p2, out);
  return true;
}

}  // namespace

// Fast path (docs/geometry.md, "Fast path"): only the side matrix of b's vertices with
// respect to a's edges (half the work of the robust path). Clipping b's edges to a gives
// the chains of b's boundary inside a, their end points (the crossings) and, for each
// crossing, the edge of a it lies on. The overlap boundary then follows a's boundary from
// one chain's end to the next chain's start (convexity: both boundaries are visited in
// CCW order), so a's vertices inside b need no test. Divisions happen only at crossings.
// With `next` (wide pairs, has_wide_hints), a chain assembly of exactly two crossings
// also leaves the pair's next hint there.
template <class Rows>
bool chains_core(std::span<const Vec2> a, std::span<const Vec2> b, const Soa& pa, const Soa& pb, Rows db,
                 const std::uint32_t* vb, const std::uint32_t* zb, Overlap& out, std::uint16_t* next = nullptr);

namespace {
int walk(std::span<const Vec2> a, std::span<const Vec2> b, Vec2 o, const Soa& pa, const Soa& pb, std::uint16_t hint,
         std::uint16_t& next, Overlap& out);
}  // namespace

// With `next` (a wide pair: docs/geometry.md, "Wide pairs"), a certified `hint` decides
// first (the walk, as two_crossings takes it for smaller pairs), and the chain assembly
// leaves the next hint.
static bool intersect_chains(std::span<const Vec2> a, std::span<const Vec2> b, Overlap& out, std::uint16_t hint = 0,
                             std::uint16_t* next = nullptr) {
  out = Overlap{};
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  if (n < 3 || m < 3 || n > N || m > N) return false;

  const Vec2 o = a[0];  // local origin for round-off
  Soa pa, pb;
  load(a, o, pa);
  load(b, o, pb, false);  // b's vertices are the rows of the side matrix: no padding
  if (pa.hi_x <= pb.lo_x || pb.hi_x <= pa.lo_x || pa.hi_y <= pb.lo_y || pb.hi_y <= pa.lo_y) return false;
  if (next && (hint & kOverlapHintValid)) {
    const int r = walk(a, b, o, pa, pb, hint, *next, out);
    if (r >= 0) return r == 1;  // -1 (an implausible area) and -2 (no certificate): the general rules
  }

  alignas(16) double db[N][NP];  // db[k][i]: vertex k of b w.r.t. edge i of a
  std::uint32_t vb[N], zb[N];
  side_matrix(pb, m, pa, n, db, vb, zb);
  return chains_core(a, b, pa, pb, db, vb, zb, out, next);
}

// The chain assembly of intersect_chains from a side matrix already computed (rows: b's
// vertices, columns: a's edges; vb, zb: masks of negative / exactly-zero entries).
template <class Rows>
bool chains_core(std::span<const Vec2> a, std::span<const Vec2> b, const Soa& pa, const Soa& pb, Rows db,
                 const std::uint32_t* vb, const std::uint32_t* zb, Overlap& out, std::uint16_t* next) {
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  const Vec2 o = a[0];
  const double size = std::min(std::max(pa.hi_x - pa.lo_x, pa.hi_y - pa.lo_y),
                               std::max(pb.hi_x - pb.lo_x, pb.hi_y - pb.lo_y));
  // Classify the edges k -> k+1 of b with bit masks: both end points inside a (whole edge
  // is a piece), both beyond one edge line of a (empty), or crossing. Only the crossing
  // edges (typically two) are clipped, so there is no data-dependent branch per edge.
  const std::uint32_t valid = (m >= 32) ? 0xffffffffu : ((1u << m) - 1u);
  const auto nxt = [m, valid](std::uint32_t x) {  // bit k of the result = bit k+1 of x
    return ((x >> 1) | (x << (m - 1))) & valid;
  };
  const auto prv = [m, valid](std::uint32_t x) {  // bit k of the result = bit k-1 of x
    return ((x << 1) | (x >> (m - 1))) & valid;
  };
  std::uint32_t inside = 0, beyond = 0, onb = 0;
  for (int k = 0; k < m; ++k) {
    const int l = (k + 1 == m) ? 0 : k + 1;
    inside |= static_cast<std::uint32_t>(vb[k] == 0) << k;
    beyond |= static_cast<std::uint32_t>((vb[k] & vb[l]) != 0) << k;
    onb |= static_cast<std::uint32_t>(zb[k] != 0) << k;
  }
  const std::uint32_t full = inside & nxt(inside);
  const std::uint32_t crossing = valid & ~full & ~beyond;

  // Clip the crossing edges. Parameters are kept as fractions t = num / den (den > 0) and
  // compared by cross-multiplication; the division is done only for chain end points.
  double n0[N], d0[N], n1[N], d1[N];
  int i0[N], i1[N];  // edge of a that bounds the piece at t0 / t1 (-1: vertex of b)
  std::uint32_t has = full, at_start = full, at_end = full;
  for (std::uint32_t bits = crossing; bits; bits &= bits - 1) {
    const int k = std::countr_zero(bits);
    const int l = (k + 1 == m) ? 0 : k + 1;
    const std::uint32_t vk = vb[k], vl = vb[l];
    // First violated half-plane of each end point without a branch (select), since it
    // always wins against t0 = 0 / t1 = 1; the rare further ones in short loops.
    const int f0 = vk ? std::countr_zero(vk) : 0, f1 = vl ? std::countr_zero(vl) : 0;
    const double g0 = db[k][f0], h0 = db[l][f0], g1 = db[k][f1], h1 = db[l][f1];
    double a0 = vk ? -g0 : 0.0, b0 = vk ? h0 - g0 : 1.0;  // entering: e0 < 0 <= e1
    double a1 = vl ? g1 : 1.0, b1 = vl ? g1 - h1 : 1.0;   // leaving: e1 < 0 <= e0
    int j0 = vk ? f0 : -1, j1 = vl ? f1 : -1;
    for (std::uint32_t c = vk & (vk - 1); c; c &= c - 1) {
      const int i = std::countr_zero(c);
      const double e0 = db[k][i], e1 = db[l][i];
      const double num = -e0, den = e1 - e0;
      if (num * b0 > a0 * den) { a0 = num; b0 = den; j0 = i; }
    }
    for (std::uint32_t c = vl & (vl - 1); c; c &= c - 1) {
      const int i = std::countr_zero(c);
      const double e0 = db[k][i], e1 = db[l][i];
      const double num = e0, den = e0 - e1;
      if (num * b1 < a1 * den) { a1 = num; b1 = den; j1 = i; }
    }
    n0[k] = a0; d0[k] = b0; n1[k] = a1; d1[k] = b1; i0[k] = j0; i1[k] = j1;
    const bool ok = a0 * b1 < a1 * b0;  // t0 < t1: non-empty, positive length
    has |= static_cast<std::uint32_t>(ok) << k;
    at_start |= static_cast<std::uint32_t>(ok && j0 < 0) << k;
    at_end |= static_cast<std::uint32_t>(ok && j1 < 0) << k;
  }
  // Edges of b on the line of an edge of a (both end points with an exactly-zero side for
  // the same edge of a; tessellation neighbours, identical grains). Rare.
  for (std::uint32_t bits = has & onb & nxt(onb); bits; bits &= bits - 1) {
    const int k = std::countr_zero(bits);
    const int l = (k + 1 == m) ? 0 : k + 1;
    if (const std::uint32_t common = zb[k] & zb[l]) {
      const int i = std::countr_zero(common);
      if (pa.ex[i] * pb.ex[k] + pa.ey[i] * pb.ey[k] < 0.0) return false;  // separating line: touching
      const std::uint32_t drop = ~(1u << k);  // same direction: followed on a's side instead
      has &= drop;
      at_start &= drop;
      at_end &= drop;
    }
  }
  const std::uint32_t starts = has & ~(at_start & prv(at_end));  // chain starts (crossings)
  const std::uint32_t ends = has & ~(at_end & nxt(at_start));    // chain ends (crossings)

  if (starts == 0) {
    if (has == valid) {  // b's whole boundary inside a: b is contained in a
      const double area = polygon_area(b);
      if (!(area > kTouchAreaRel * size * size)) return false;
      finish(a, b, area, polygon_centroid(b), Vec2{}, 0, {}, {}, out);
      return true;
    }
    if (has != 0) return intersect_robust(a, b, out);  // inconsistent: cannot happen exactly
    // No part of b's boundary inside a: a inside b, or no overlap. A vertex of a outside b
    // means no overlap, unless another one is strictly inside b: then b's boundary must
    // enter a, and clipping missed it at a round-off tie (a corner of a within ulps of an
    // edge line of b, cutting a piece of b's edge too short to keep): the robust path.
    bool some_out = false, some_in = false;
    for (int i = 0; i < n; ++i) {
      bool out_i = false, in_i = true;
      for (int k = 0; k < m && !out_i; ++k) {
        const double s = pb.ex[k] * (pa.y[i] - pb.y[k]) - pb.ey[k] * (pa.x[i] - pb.x[k]);
        out_i = s < 0.0;
        in_i = in_i && s > 0.0;
      }
      some_out = some_out || out_i;
      some_in = some_in || in_i;
    }
    if (some_out) return some_in ? intersect_robust(a, b, out) : false;
    const double area = polygon_area(a);
    if (!(area > kTouchAreaRel * size * size)) return false;
    finish(a, b, area, polygon_centroid(a), Vec2{}, 0, {}, {}, out);
    return true;
  }

  // Assemble the overlap polygon: for each chain of b, its start crossing, b's vertices,
  // its end crossing; then a's vertices up to the next chain's start.
  // Green's theorem is accumulated on the fly as the vertices are emitted (shoelace,
  // relative to the local origin); no polygon is stored.
  double a2 = 0.0, cx = 0.0, cy = 0.0;
  Vec2 prev{}, first{};
  int cnt = 0, a_used = 0;
  const auto emit = [&](Vec2 w) {
    if (cnt++ == 0) {
      first = w;
    } else {
      const double cr = cross(prev, w);
      a2 += cr;
      cx += (prev.x + w.x) * cr;
      cy += (prev.y + w.y) * cr;
    }
    prev = w;
  };
  const int chains = bitcount(starts);
  Vec2 s_sum{}, first_s, first_e;
  int first_is = -1, prev_ie = -1;
  int first_k = -1, first_ke = -1;  // b's edges of the first chain's start and end crossings
  bool proper = true;               // both crossings of the edges' interiors (the hint's kind)
  int k = std::countr_zero(starts);
  for (int c = 0; c < chains; ++c) {
    // Start crossing of the chain at piece k.
    Vec2 ps;
    int is;
    if ((at_start >> k) & 1u) {
      ps = Vec2{pb.x[k], pb.y[k]};
      if (zb[k] == 0) return intersect_robust(a, b, out);
      is = std::countr_zero(zb[k]);  // vertex of b lying on this edge of a
    } else {
      const double t = n0[k] / d0[k];
      ps = Vec2{pb.x[k] + t * pb.ex[k], pb.y[k] + t * pb.ey[k]};
      is = i0[k];
    }
    if (c == 0) {
      first_is = is;
      first_k = k;
      proper = !((at_start >> k) & 1u);
    } else {
      // a's vertices from the previous end crossing (on edge prev_ie) to this start.
      for (int v = prev_ie; v != is;) {
        v = (v + 1 == n) ? 0 : v + 1;
        emit(Vec2{pa.x[v], pa.y[v]});
        if (++a_used > n) return intersect_robust(a, b, out);
      }
    }
    emit(ps);
    // Follow the chain through b's vertices until its end piece.
    int guard = 0;
    while (!((ends >> k) & 1u)) {
      k = (k + 1 == m) ? 0 : k + 1;
      emit(Vec2{pb.x[k], pb.y[k]});
      if (++guard > m) return intersect_robust(a, b, out);
    }
    const int l = (k + 1 == m) ? 0 : k + 1;
    Vec2 pe;
    int ie;
    if ((at_end >> k) & 1u) {
      pe = Vec2{pb.x[l], pb.y[l]};
      if (zb[l] == 0) return intersect_robust(a, b, out);
      ie = std::countr_zero(zb[l]);
    } else {
      const double t = n1[k] / d1[k];
      pe = Vec2{pb.x[k] + t * pb.ex[k], pb.y[k] + t * pb.ey[k]};
      ie = i1[k];
    }
    emit(pe);
    s_sum += pe - ps;
    if (c == 0) {
      first_s = ps;
      first_e = pe;
      first_ke = k;
      proper = proper && !((at_end >> k) & 1u);
    }
    prev_ie = ie;
    // Next chain start after piece k (cyclically).
    const std::uint32_t later = (k + 1 >= 32) ? 0u : (starts & ~((2u << k) - 1u));
    k = later ? std::countr_zero(later) : std::countr_zero(starts);
  }
  for (int v = prev_ie; v != first_is;) {
    v = (v + 1 == n) ? 0 : v + 1;
    emit(Vec2{pa.x[v], pa.y[v]});
    if (++a_used > n) return intersect_robust(a, b, out);
  }

  {
    const double cr = cross(prev, first);  // close the polygon
    a2 += cr;
    cx += (prev.x + first.x) * cr;
    cy += (prev.y + first.y) * cr;
  }
  const double area = 0.5 * a2;
  if (!std::isfinite(area)) return false;
  if (!(area > kTouchAreaRel * size * size)) return false;
  // Consistency check against a topology error from round-off at a near-tie: the overlap
  // can be no larger than either polygon's bounding box.
  const double box = std::min((pa.hi_x - pa.lo_x) * (pa.hi_y - pa.lo_y), (pb.hi_x - pb.lo_x) * (pb.hi_y - pb.lo_y));
  if (area > box * (1.0 + 1e-12)) return intersect_robust(a, b, out);
  const double inv = 1.0 / (3.0 * a2);  // one division for both centroid components
  finish(a, b, area, o + Vec2{cx * inv, cy * inv}, s_sum, 2 * chains, o + first_s, o + first_e, out);
  if (next && chains == 1 && proper) {
    // The entering crossing is the start (b's edge first_k through a's edge first_is), the
    // leaving one the end (first_ke, prev_ie). Longer chains could not certify.
    const int lb = (first_ke - first_k + m) % m, la = (first_is - prev_ie + n) % n;
    if (lb <= 2 && la <= 2) *next = wide_hint(first_k, first_is, lb, la);
  }
  return true;
}

namespace {

// ---------------------------------------------------------------------------------------
// Two-crossing path (docs/geometry.md, "Two-crossing path"): the common case of two
// polygons of at most 8 vertices whose boundaries cross exactly twice, without exact
// zeros in the side values. Branch-light: no walk along the chains.
//
// One pass over b's vertices k (rows) with a's vertices/edges i in SIMD lanes gives both
//   db[k][i] = cross(E_i(a), b_k - a_i)  (side of b's vertex k w.r.t. a's edge line i)
//   da[k][i] = cross(E_k(b), a_i - b_k)  (side of a's vertex i w.r.t. b's edge line k)
// sharing the differences a_i - b_k. Edge k of b and edge i of a cross properly iff b_k,
// b_{k+1} are on different sides of line i and a_i, a_{i+1} on different sides of line k:
// one bit (8k + i) of a 64-bit crossing matrix. With exactly two bits, the overlap
// boundary is P1 (b enters a), b's vertices k1+1..k2, P2 (b leaves a), a's vertices
// i2+1..i1. Its Green sums are the four pieces at the crossings plus each polygon's edge
// terms weighted +1 / 0 by bit masks (a chain of b with no vertex, k1 == k2, gets -c_k,
// which is exactly what the collinear points P1, P2 on edge k need), so a chain costs
// the same whatever its length. Three or more bits take many_crossings (three always
// fail its checks). Anything else (no crossing or one, containment, an exact zero,
// inconsistent signs at a round-off tie, more than 8 vertices) goes to intersect_chains.
// ---------------------------------------------------------------------------------------

constexpr int kPairMax = overlap_rules::kTwoCrossingMaxVertices;

struct PairMatrix {
  alignas(64) double db[kPairMax][kPairMax];
  std::uint32_t nb[kPairMax];  // bit i: b's vertex k violates a's edge line i (db < 0)
  std::uint32_t na[kPairMax];  // bit i: a's vertex i violates b's edge line k (da < 0)
  std::uint32_t zero;          // any exact zero in either matrix (bit per lane, OR over rows)
};

// SIMD level: 0 = SSE2 (x86-64 baseline) or scalar, 1 = AVX2, 2 = AVX-512F. Every level
// performs the same IEEE multiplications and subtractions per lane (no FMA), so all give
// bit-identical results (tested through detail::set_overlap_simd_limit).
#if defined(__x86_64__) && defined(__GNUC__)
const int g_simd_cpu = __builtin_cpu_supports("avx512f") ? 2 : (__builtin_cpu_supports("avx2") ? 1 : 0);
#else
const int g_simd_cpu = 0;
#endif
int g_simd = g_simd_cpu;

#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12 warns about the intentionally undefined source operands inside its own AVX-512
// intrinsics (-Wuninitialized false positive) and about the ABI of the vector struct
// returned by an always-inline helper; neither applies.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wpsabi"
struct Regs512 {
  __m512d x, y, ex, ey;
};
// Shifted vertices, edge vectors and bounding box of one polygon (lanes >= size: junk).
__attribute__((target("avx512f"), always_inline)) inline Regs512 get512(std::span<const Vec2> v, __m512d oo, Soa& s) {
  const __m512i ix = _mm512_set_epi64(14, 12, 10, 8, 6, 4, 2, 0), iy = _mm512_set_epi64(15, 13, 11, 9, 7, 5, 3, 1);
  const __m512i iota = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0), one = _mm512_set1_epi64(1);
  const int k = static_cast<int>(v.size());
  const double* d = &v[0].x;
  const __mmask8 mlo = static_cast<__mmask8>(k >= 4 ? 0xff : (1u << (2 * k)) - 1u);
  const __mmask8 mhi = static_cast<__mmask8>(k > 4 ? (1u << (2 * (k - 4))) - 1u : 0u);
  const __m512d lo = _mm512_sub_pd(_mm512_maskz_loadu_pd(mlo, d), oo);
  const __m512d hi = (k > 4) ? _mm512_sub_pd(_mm512_maskz_loadu_pd(mhi, d + 8), oo) : lo;
  Regs512 r;
  r.x = _mm512_permutex2var_pd(lo, ix, hi);
  r.y = _mm512_permutex2var_pd(lo, iy, hi);
  const __m512i nx = _mm512_add_epi64(iota, one);
  const __m512i nxt = _mm512_maskz_mov_epi64(_mm512_cmplt_epi64_mask(nx, _mm512_set1_epi64(k)), nx);
  r.ex = _mm512_sub_pd(_mm512_permutexvar_pd(nxt, r.x), r.x);
  r.ey = _mm512_sub_pd(_mm512_permutexvar_pd(nxt, r.y), r.y);
  _mm512_store_pd(s.x, r.x);
  _mm512_store_pd(s.y, r.y);
  _mm512_store_pd(s.ex, r.ex);
  _mm512_store_pd(s.ey, r.ey);
  // Box from the interleaved (x, y) lanes; lanes not loaded repeat the first two vertices.
  const __m512d v0 = _mm512_broadcast_f64x4(_mm512_castpd512_pd256(lo));
  const __m512d l2 = _mm512_mask_mov_pd(v0, mlo, lo), h2 = _mm512_mask_mov_pd(v0, mhi, hi);
  const __m512d mn = _mm512_min_pd(l2, h2), mx = _mm512_max_pd(l2, h2);
  const __m256d mn4 = _mm256_min_pd(_mm512_castpd512_pd256(mn), _mm512_extractf64x4_pd(mn, 1));
  const __m256d mx4 = _mm256_max_pd(_mm512_castpd512_pd256(mx), _mm512_extractf64x4_pd(mx, 1));
  const __m128d mn2 = _mm_min_pd(_mm256_castpd256_pd128(mn4), _mm256_extractf128_pd(mn4, 1));
  const __m128d mx2 = _mm_max_pd(_mm256_castpd256_pd128(mx4), _mm256_extractf128_pd(mx4, 1));
  s.lo_x = _mm_cvtsd_f64(mn2);
  s.lo_y = _mm_cvtsd_f64(_mm_unpackhi_pd(mn2, mn2));
  s.hi_x = _mm_cvtsd_f64(mx2);
  s.hi_y = _mm_cvtsd_f64(_mm_unpackhi_pd(mx2, mx2));
  return r;
}

// AVX-512 level: the polygons go straight from the caller's arrays (Vec2 = two doubles)
// into registers (de-interleaved with permutes), so the side matrix does not reload data
// just written by scalar stores (a store-forwarding stall). Fills pa, pb like load() for
// the lanes < n (bit-identical values: the same subtraction of the origin, the same edge
// differences), bounding boxes included.
__attribute__((target("avx512f"))) void pair_setup_avx512(std::span<const Vec2> a, std::span<const Vec2> b, Vec2 o,
                                                           Soa& pa, Soa& pb, PairMatrix& pm) {
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  const __m512d oo = _mm512_set_pd(o.y, o.x, o.y, o.x, o.y, o.x, o.y, o.x);
  const Regs512 ra = get512(a, oo, pa);
  get512(b, oo, pb);
  const __mmask8 valid = static_cast<__mmask8>((1u << n) - 1u);
  const __m512d z = _mm512_setzero_pd();
  __mmask8 zr = 0;
  for (int k = 0; k < m; ++k) {
    const __m512d dx = _mm512_sub_pd(ra.x, _mm512_set1_pd(pb.x[k]));
    const __m512d dy = _mm512_sub_pd(ra.y, _mm512_set1_pd(pb.y[k]));
    const __m512d vb = _mm512_sub_pd(_mm512_mul_pd(ra.ey, dx), _mm512_mul_pd(ra.ex, dy));
    const __m512d va = _mm512_sub_pd(_mm512_mul_pd(_mm512_set1_pd(pb.ex[k]), dy),
                                     _mm512_mul_pd(_mm512_set1_pd(pb.ey[k]), dx));
    _mm512_store_pd(pm.db[k], vb);
    pm.nb[k] = _mm512_mask_cmp_pd_mask(valid, vb, z, _CMP_LT_OQ);
    pm.na[k] = _mm512_mask_cmp_pd_mask(valid, va, z, _CMP_LT_OQ);
    zr |= _mm512_mask_cmp_pd_mask(valid, vb, z, _CMP_EQ_OQ) | _mm512_mask_cmp_pd_mask(valid, va, z, _CMP_EQ_OQ);
  }
  pm.zero = zr;
}
#pragma GCC diagnostic pop

// AVX2 level of the same idea as pair_setup_avx512: one polygon (3..8 vertices) from the
// caller's array into structure-of-arrays with 256-bit stores only, so that the side
// matrix's vector loads are forwarded from these stores instead of stalling on scalar
// ones. Same values as load() for the lanes < size.
__attribute__((target("avx2"))) void load_avx2(std::span<const Vec2> v, Vec2 o, Soa& s) {
  const int k = static_cast<int>(v.size());
  const double* d = &v[0].x;
  const __m256d oo = _mm256_set_pd(o.y, o.x, o.y, o.x);
  const __m256i iota = _mm256_set_epi64x(3, 2, 1, 0);
  const __m256i iota_hi = _mm256_set_epi64x(7, 6, 5, 4);
  __m256d l[4], r[4];
  for (int q = 0; q < 4; ++q) {
    // Masked loads: doubles past the end of the array are not read (give 0 -> junk lanes).
    const __m256i mq = _mm256_cmpgt_epi64(_mm256_set1_epi64x(2 * k - 4 * q), iota);
    const __m256i mr = _mm256_cmpgt_epi64(_mm256_set1_epi64x(2 * k - 2 - 4 * q), iota);
    l[q] = _mm256_sub_pd(_mm256_maskload_pd(d + 4 * q, mq), oo);      // vertices 2q, 2q+1
    r[q] = _mm256_sub_pd(_mm256_maskload_pd(d + 2 + 4 * q, mr), oo);  // vertices 2q+1, 2q+2
  }
  const __m256d x_lo = _mm256_permute4x64_pd(_mm256_unpacklo_pd(l[0], l[1]), 0xD8);
  const __m256d y_lo = _mm256_permute4x64_pd(_mm256_unpackhi_pd(l[0], l[1]), 0xD8);
  const __m256d x_hi = _mm256_permute4x64_pd(_mm256_unpacklo_pd(l[2], l[3]), 0xD8);
  const __m256d y_hi = _mm256_permute4x64_pd(_mm256_unpackhi_pd(l[2], l[3]), 0xD8);
  // Next vertex: lane i holds vertex i+1, and lane k-1 vertex 0 (closing edge).
  const __m256d x0 = _mm256_permute4x64_pd(x_lo, 0x00), y0 = _mm256_permute4x64_pd(y_lo, 0x00);
  const __m256i last = _mm256_set1_epi64x(k - 1);
  const __m256d w_lo = _mm256_castsi256_pd(_mm256_cmpeq_epi64(iota, last));
  const __m256d w_hi = _mm256_castsi256_pd(_mm256_cmpeq_epi64(iota_hi, last));
  const __m256d xn_lo = _mm256_blendv_pd(_mm256_permute4x64_pd(_mm256_unpacklo_pd(r[0], r[1]), 0xD8), x0, w_lo);
  const __m256d yn_lo = _mm256_blendv_pd(_mm256_permute4x64_pd(_mm256_unpackhi_pd(r[0], r[1]), 0xD8), y0, w_lo);
  const __m256d xn_hi = _mm256_blendv_pd(_mm256_permute4x64_pd(_mm256_unpacklo_pd(r[2], r[3]), 0xD8), x0, w_hi);
  const __m256d yn_hi = _mm256_blendv_pd(_mm256_permute4x64_pd(_mm256_unpackhi_pd(r[2], r[3]), 0xD8), y0, w_hi);
  _mm256_store_pd(s.x, x_lo);
  _mm256_store_pd(s.x + 4, x_hi);
  _mm256_store_pd(s.y, y_lo);
  _mm256_store_pd(s.y + 4, y_hi);
  _mm256_store_pd(s.ex, _mm256_sub_pd(xn_lo, x_lo));
  _mm256_store_pd(s.ex + 4, _mm256_sub_pd(xn_hi, x_hi));
  _mm256_store_pd(s.ey, _mm256_sub_pd(yn_lo, y_lo));
  _mm256_store_pd(s.ey + 4, _mm256_sub_pd(yn_hi, y_hi));
  // Box over the lanes < k (others replaced by vertex 0).
  const __m256i kk = _mm256_set1_epi64x(k);
  const __m256d v_lo = _mm256_castsi256_pd(_mm256_cmpgt_epi64(kk, iota));
  const __m256d v_hi = _mm256_castsi256_pd(_mm256_cmpgt_epi64(kk, iota_hi));
  const __m256d xa = _mm256_blendv_pd(x0, x_lo, v_lo), xb = _mm256_blendv_pd(x0, x_hi, v_hi);
  const __m256d ya = _mm256_blendv_pd(y0, y_lo, v_lo), yb = _mm256_blendv_pd(y0, y_hi, v_hi);
  // Interleave min/max of x and y so one reduction does both: (minx, miny) lanes.
  const __m256d mnx = _mm256_min_pd(xa, xb), mny = _mm256_min_pd(ya, yb);
  const __m256d mxx = _mm256_max_pd(xa, xb), mxy = _mm256_max_pd(ya, yb);
  __m128d a2 = _mm_min_pd(_mm256_castpd256_pd128(mnx), _mm256_extractf128_pd(mnx, 1));
  __m128d b2 = _mm_min_pd(_mm256_castpd256_pd128(mny), _mm256_extractf128_pd(mny, 1));
  __m128d c2 = _mm_max_pd(_mm256_castpd256_pd128(mxx), _mm256_extractf128_pd(mxx, 1));
  __m128d d2 = _mm_max_pd(_mm256_castpd256_pd128(mxy), _mm256_extractf128_pd(mxy, 1));
  s.lo_x = _mm_cvtsd_f64(_mm_min_sd(a2, _mm_unpackhi_pd(a2, a2)));
  s.lo_y = _mm_cvtsd_f64(_mm_min_sd(b2, _mm_unpackhi_pd(b2, b2)));
  s.hi_x = _mm_cvtsd_f64(_mm_max_sd(c2, _mm_unpackhi_pd(c2, c2)));
  s.hi_y = _mm_cvtsd_f64(_mm_max_sd(d2, _mm_unpackhi_pd(d2, d2)));
}

__attribute__((target("avx2"))) void pair_matrix_avx2(const Soa& pa, int n, const Soa& pb, int m,
                                                       PairMatrix& pm) {
  const std::uint32_t valid = (1u << n) - 1u;
  const __m256d z = _mm256_setzero_pd();
  std::uint32_t zr = 0;
  for (int k = 0; k < m; ++k) {
    const __m256d bx = _mm256_set1_pd(pb.x[k]), by = _mm256_set1_pd(pb.y[k]);
    const __m256d bex = _mm256_set1_pd(pb.ex[k]), bey = _mm256_set1_pd(pb.ey[k]);
    std::uint32_t nb = 0, na = 0;
    for (int c = 0; c < n; c += 4) {
      const __m256d dx = _mm256_sub_pd(_mm256_loadu_pd(pa.x + c), bx);
      const __m256d dy = _mm256_sub_pd(_mm256_loadu_pd(pa.y + c), by);
      const __m256d vb = _mm256_sub_pd(_mm256_mul_pd(_mm256_loadu_pd(pa.ey + c), dx),
                                       _mm256_mul_pd(_mm256_loadu_pd(pa.ex + c), dy));
      const __m256d va = _mm256_sub_pd(_mm256_mul_pd(bex, dy), _mm256_mul_pd(bey, dx));
      _mm256_storeu_pd(pm.db[k] + c, vb);
      nb |= static_cast<std::uint32_t>(_mm256_movemask_pd(_mm256_cmp_pd(vb, z, _CMP_LT_OQ))) << c;
      na |= static_cast<std::uint32_t>(_mm256_movemask_pd(_mm256_cmp_pd(va, z, _CMP_LT_OQ))) << c;
      zr |= static_cast<std::uint32_t>(
                _mm256_movemask_pd(_mm256_or_pd(_mm256_cmp_pd(vb, z, _CMP_EQ_OQ), _mm256_cmp_pd(va, z, _CMP_EQ_OQ))))
            << c;
    }
    pm.nb[k] = nb & valid;
    pm.na[k] = na & valid;
  }
  pm.zero = zr & valid;
}
#endif

void pair_matrix_base(const Soa& pa, int n, const Soa& pb, int m, PairMatrix& pm) {
  const std::uint32_t valid = (1u << n) - 1u;
  std::uint32_t zr = 0;
  for (int k = 0; k < m; ++k) {
    std::uint32_t nb = 0, na = 0;
    for (int i = 0; i < n; ++i) {
      const double dx = pa.x[i] - pb.x[k], dy = pa.y[i] - pb.y[k];
      const double vb = pa.ey[i] * dx - pa.ex[i] * dy;
      const double va = pb.ex[k] * dy - pb.ey[k] * dx;
      pm.db[k][i] = vb;
      nb |= static_cast<std::uint32_t>(vb < 0.0) << i;
      na |= static_cast<std::uint32_t>(va < 0.0) << i;
      zr |= static_cast<std::uint32_t>(vb == 0.0 || va == 0.0) << i;
    }
    pm.nb[k] = nb;
    pm.na[k] = na;
  }
  pm.zero = zr & valid;
}


// Green terms of a boundary piece u -> v: 2A, and 6A times the centroid.
struct G3 {
  double a = 0.0, x = 0.0, y = 0.0;
};
inline G3 piece(double ux, double uy, double vx, double vy) {
  const double c = ux * vy - uy * vx;
  return {c, (ux + vx) * c, (uy + vy) * c};
}

// Green sums of a chain of a polygon's edges: the edges strictly between edge `from` and
// edge `to` (CCW, cyclic), or minus edge `from` when from == to (a chain of the overlap
// boundary with no vertex of this polygon: then the crossing points P, Q both lie on that
// edge and piece(P, v_{from+1}) - term(from) + piece(v_from, Q) = piece(P, Q) exactly in
// exact arithmetic). Branch-free: every edge gets the weight +1, -1 or 0 through bit
// masks, and the 8 lanes are summed in a fixed tree order, the same on every SIMD level:
// ((l0 + l4) + (l2 + l6)) + ((l1 + l5) + (l3 + l7)). Edge terms: c = cross(v_i, e_i) (=
// cross(v_i, v_{i+1})), 2A = sum c, 6A x_c = sum (2 x_i + e_x,i) c.
inline void chain_masks(int from, int to, int n, std::uint32_t& pos, std::uint32_t& neg) {
  const bool same = from == to;
  const int s = (from + 1 == n) ? 0 : from + 1;
  const int len = (to - from - 1 < 0) ? to - from - 1 + n : to - from - 1;
  const std::uint32_t low = (1u << len) - 1u;
  const std::uint32_t rot = ((low << s) | (low >> (n - s))) & ((1u << n) - 1u);
  pos = same ? 0u : rot;
  neg = same ? (1u << from) : 0u;
}

inline double tree8(const double* l) { return ((l[0] + l[4]) + (l[2] + l[6])) + ((l[1] + l[5]) + (l[3] + l[7])); }

G3 chain_sum_base(const Soa& p, int n, std::uint32_t pos, std::uint32_t neg) {
  double la[8], lx[8], ly[8];
  for (int i = 0; i < 8; ++i) {
    la[i] = lx[i] = ly[i] = 0.0;
    if (i >= n) continue;
    const double c = p.x[i] * p.ey[i] - p.y[i] * p.ex[i];
    const double mx = ((p.x[i] + p.x[i]) + p.ex[i]) * c, my = ((p.y[i] + p.y[i]) + p.ey[i]) * c;
    if ((pos >> i) & 1u) {
      la[i] = c; lx[i] = mx; ly[i] = my;
    } else if ((neg >> i) & 1u) {
      la[i] = 0.0 - c; lx[i] = 0.0 - mx; ly[i] = 0.0 - my;
    }
  }
  return {tree8(la), tree8(lx), tree8(ly)};
}

#if defined(__x86_64__) && defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
__attribute__((target("avx512f"))) G3 chain_sum_avx512(const Soa& p, std::uint32_t pos, std::uint32_t neg) {
  const __m512d x = _mm512_load_pd(p.x), y = _mm512_load_pd(p.y);
  const __m512d ex = _mm512_load_pd(p.ex), ey = _mm512_load_pd(p.ey);
  const __m512d c = _mm512_sub_pd(_mm512_mul_pd(x, ey), _mm512_mul_pd(y, ex));
  const __m512d mx = _mm512_mul_pd(_mm512_add_pd(_mm512_add_pd(x, x), ex), c);
  const __m512d my = _mm512_mul_pd(_mm512_add_pd(_mm512_add_pd(y, y), ey), c);
  const __m512d z = _mm512_setzero_pd();
  const __mmask8 mp = static_cast<__mmask8>(pos), mn = static_cast<__mmask8>(neg);
  // Lane values pos ? v : (neg ? 0 - v : +0), then the fixed tree sum.
  G3 r;
  double* out[3] = {&r.a, &r.x, &r.y};
  const __m512d vs[3] = {c, mx, my};
  for (int q = 0; q < 3; ++q) {
    const __m512d v = _mm512_mask_sub_pd(_mm512_maskz_mov_pd(mp, vs[q]), mn, z, vs[q]);
    const __m256d t = _mm256_add_pd(_mm512_castpd512_pd256(v), _mm512_extractf64x4_pd(v, 1));
    const __m128d u = _mm_add_pd(_mm256_castpd256_pd128(t), _mm256_extractf128_pd(t, 1));
    *out[q] = _mm_cvtsd_f64(_mm_add_sd(u, _mm_unpackhi_pd(u, u)));
  }
  return r;
}
#pragma GCC diagnostic pop
#endif

// The edge terms of p weighted by the masks pos (+1) and neg (-1), in the fixed tree order.
inline G3 chain_sum_masked(const Soa& p, int n, std::uint32_t pos, std::uint32_t neg) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (g_simd >= 2) return chain_sum_avx512(p, pos, neg);
#endif
  return chain_sum_base(p, n, pos, neg);
}

inline G3 chain_sum(const Soa& p, int n, int from, int to) {
  std::uint32_t pos, neg;
  chain_masks(from, to, n, pos, neg);
  return chain_sum_masked(p, n, pos, neg);
}

// chain_sum of a chain that weights at most one edge (from == to: edge `from`, -1; `to`
// two on: edge from + 1, +1; next to it: none), for polygons of any vertex count up to N.
// chain_sum's tree adds +0 to a lone term (and to +0), and term + 0 is that sum bit for bit,
// so for such chains the two agree exactly (chain1_8 of overlap_batch.cpp is the same).
inline G3 chain_sum_short(const Soa& p, int n, int from, int to) {
  const int f1 = (from + 1 == n) ? 0 : from + 1;
  const bool neg = from == to, pos = !neg && to == ((f1 + 1 == n) ? 0 : f1 + 1);
  if (!neg && !pos) return {};
  const int i = neg ? from : f1;
  const double c = p.x[i] * p.ey[i] - p.y[i] * p.ex[i];
  const double mx = ((p.x[i] + p.x[i]) + p.ex[i]) * c, my = ((p.y[i] + p.y[i]) + p.ey[i]) * c;
  if (neg) return {(0.0 - c) + 0.0, (0.0 - mx) + 0.0, (0.0 - my) + 0.0};
  return {c + 0.0, mx + 0.0, my + 0.0};
}

// The end of the two- and many-crossing paths: the Green sums of the overlap boundary's
// six parts (the pieces at the entering crossings on b, b's chains, the pieces at the
// leaving crossings on b, on a, a's chains, the pieces at the entering crossings on a)
// in a fixed order, the touching and sanity rules, and finish(). Returns as
// two_crossings.
inline int assemble(std::span<const Vec2> a, std::span<const Vec2> b, Vec2 o, const Soa& pa, const Soa& pb,
                    const std::array<G3, 6>& g, Vec2 s, int crossings, Vec2 p1, Vec2 p2, Overlap& out) {
  const double a2 = ((g[0].a + g[1].a) + (g[2].a + g[3].a)) + (g[4].a + g[5].a);
  const double cx = ((g[0].x + g[1].x) + (g[2].x + g[3].x)) + (g[4].x + g[5].x);
  const double cy = ((g[0].y + g[1].y) + (g[2].y + g[3].y)) + (g[4].y + g[5].y);
  const double area = 0.5 * a2;
  const double size =
      std::min(std::max(pa.hi_x - pa.lo_x, pa.hi_y - pa.lo_y), std::max(pb.hi_x - pb.lo_x, pb.hi_y - pb.lo_y));
  if (!(area > kTouchAreaRel * size * size) || !std::isfinite(area)) return 0;
  const double box = std::min((pa.hi_x - pa.lo_x) * (pa.hi_y - pa.lo_y), (pb.hi_x - pb.lo_x) * (pb.hi_y - pb.lo_y));
  if (area > box * overlap_rules::kBoxSlack) return -1;  // cannot happen; be safe
  const double inv = 1.0 / (3.0 * a2);
  finish(a, b, area, o + Vec2{cx * inv, cy * inv}, s, crossings, p1, p2, out);
  return 1;
}

// Bit k of the result is bit k + 1 of s (cyclic in n bits): the state at the next vertex.
inline std::uint32_t rotate_down(std::uint32_t s, int n) { return (s >> 1) | ((s & 1u) << (n - 1)); }

// Per byte of x (a row of a crossing matrix), b & (b - 1): nonzero where a row has two
// bits. The high bit set in each byte first keeps the subtraction from borrowing across.
inline std::uint64_t twice_per_byte(std::uint64_t x) { return x & ((x | 0x8080808080808080u) - 0x0101010101010101u); }

// Bit k: byte k of x is not zero (row k of a crossing or side matrix has a bit). The
// multiplication moves bit 8k to bit 56 + k; no two partial products meet, so no carry.
inline std::uint32_t row_bits(std::uint64_t x) {
  x |= x >> 4;
  x |= x >> 2;
  x |= x >> 1;
  return static_cast<std::uint32_t>(((x & 0x0101010101010101u) * 0x0102040810204080u) >> 56);
}

// OR of the eight bytes of x (bit i: column i of a crossing or side matrix has a bit) and
// whether some column has two.
inline std::uint32_t column_bits(std::uint64_t x, bool& twice) {
  std::uint64_t y = x | (x >> 32);
  std::uint64_t dup = x & (x >> 32);
  dup |= (y & (y >> 16)) & 0xffffu;
  y |= y >> 16;
  dup |= (y & (y >> 8)) & 0xffu;
  y |= y >> 8;
  twice = dup != 0;
  return static_cast<std::uint32_t>(y & 0xffu);
}

// The crossings of one kind (the bits of x) in ascending bit order: the crossing
// P = b_k + t e_k on b's edge k (to b_l) through a's edge i, with t as in two_crossings.
// An entering one (b enters a) adds the pieces P -> b_l to gb and a_i -> P to ga (the
// two-crossing path's g1 and g4), a leaving one b_k -> P and P -> a_{i+1} (g2, g3);
// (sx, sy) sums the points. The first one is assigned, not added to zero (which could
// turn a -0 into +0), so that the lanes of overlap_batch.cpp, which start from their
// first crossing's values, give the same bits.
void add_crossings(const Soa& pa, const Soa& pb, const PairMatrix& pm, int n, int m, std::uint64_t x, bool entering,
                   G3& gb, G3& ga, double& sx, double& sy) {
  for (bool first = true; x != 0; x &= x - 1, first = false) {
    const int q = std::countr_zero(x), k = q >> 3, i = q & 7;
    const int l = (k + 1 == m) ? 0 : k + 1;
    const double t = pm.db[k][i] / (pm.db[k][i] - pm.db[l][i]);
    const double px = pb.x[k] + t * pb.ex[k], py = pb.y[k] + t * pb.ey[k];
    G3 ub, ua;
    if (entering) {
      ub = piece(px, py, pb.x[l], pb.y[l]);
      ua = piece(pa.x[i], pa.y[i], px, py);
    } else {
      const int j = (i + 1 == n) ? 0 : i + 1;
      ub = piece(pb.x[k], pb.y[k], px, py);
      ua = piece(px, py, pa.x[j], pa.y[j]);
    }
    if (first) {
      gb = ub;
      ga = ua;
      sx = px;
      sy = py;
    } else {
      gb = {gb.a + ub.a, gb.x + ub.x, gb.y + ub.y};
      ga = {ga.a + ua.a, ga.x + ua.x, ga.y + ua.y};
      sx = sx + px;
      sy = sy + py;
    }
  }
}

// Four or more crossings (docs/geometry.md, "Two-crossing path": "Four and more
// crossings"): the overlap is bounded by k >= 2 chains of b inside a and k of a inside b,
// alternating at the 2k crossing points. Each crossing bit (8k + i) of xm is an entering
// one (E: b enters a on b's edge k through a's edge i, b_k outside a's line i) or a
// leaving one (L). The Green sums are, as on the two-crossing path, one boundary piece of
// each polygon per crossing plus weighted edge terms: +1 for an edge of b (of a) with no
// crossing whose end points lie inside the other polygon, -1 for an edge crossed twice
// (entered, then left: the telescoping rule of chain_sum). The topology is checked, not
// assumed: on each polygon's edges at most one E and one L crossing, the signs of the
// other matrix agree at every crossing (as on the two-crossing path), and the inside /
// outside state of the vertices (from the side bits) changes exactly at the crossings
// around each polygon. Anything else (a round-off tie) returns -1, for the general path.
// Pieces of the same kind are summed in ascending bit order, the first one assigned (not
// added to zero), so the lanes of overlap_batch.cpp can reproduce every bit.
int many_crossings(std::span<const Vec2> a, std::span<const Vec2> b, Vec2 o, const Soa& pa, const Soa& pb,
                   const PairMatrix& pm, std::uint64_t xm, Overlap& out) {
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  std::uint64_t nb64 = 0, na64 = 0;
  for (int k = 0; k < m; ++k) {
    nb64 |= static_cast<std::uint64_t>(pm.nb[k]) << (8 * k);
    na64 |= static_cast<std::uint64_t>(pm.na[k]) << (8 * k);
  }
  const std::uint64_t xe = xm & nb64, xl = xm & ~nb64;
  if ((xe & na64) != 0 || (xl & ~na64) != 0) return -1;  // a's signs disagree: a tie
  // b's edges (the bytes, one per edge): at most one E and one L crossing each.
  if ((twice_per_byte(xe) | twice_per_byte(xl)) != 0) return -1;
  const std::uint32_t eb = row_bits(xe), lb = row_bits(xl);
  const std::uint32_t sb = ~row_bits(nb64) & ((1u << m) - 1u);  // b's vertices inside a
  // a's edges: a leaves b at an E crossing, enters it at an L one.
  bool twice_e, twice_l, unused;
  const std::uint32_t ea = column_bits(xe, twice_e), la = column_bits(xl, twice_l);
  const std::uint32_t sa = ~column_bits(na64, unused) & ((1u << n) - 1u);
  if (twice_e || twice_l) return -1;
  // Along b: outside before an E, inside before an L alone; the state flips at each one.
  if ((eb & sb) != 0 || (lb & ~eb & ~sb) != 0 || rotate_down(sb, m) != (sb ^ eb ^ lb)) return -1;
  if ((la & sa) != 0 || (ea & ~la & ~sa) != 0 || rotate_down(sa, n) != (sa ^ ea ^ la)) return -1;

  G3 g1, g2, g3, g4;
  double sex = 0.0, sey = 0.0, slx = 0.0, sly = 0.0;  // sums of the E and the L points
  add_crossings(pa, pb, pm, n, m, xe, true, g1, g4, sex, sey);
  add_crossings(pa, pb, pm, n, m, xl, false, g2, g3, slx, sly);
  const G3 gb = chain_sum_masked(pb, m, sb & ~(eb | lb), eb & lb);
  const G3 ga = chain_sum_masked(pa, n, sa & ~(ea | la), ea & la);
  // S = sum over b's chains of (end - start) = sum of the L points - sum of the E points.
  const int crossings = bitcount(static_cast<std::uint32_t>(xm)) + bitcount(static_cast<std::uint32_t>(xm >> 32));
  return assemble(a, b, o, pa, pb, {g1, gb, g2, g3, ga, g4}, Vec2{slx - sex, sly - sey}, crossings, o, o, out);
}

// The side matrices' entries, formed as every SIMD level and the lanes form them: b's
// vertex (px, py) with respect to a's edge line i, and a's vertex with respect to b's k.
inline double side_of_b(const Soa& pa, int i, double px, double py) {
  return pa.ey[i] * (pa.x[i] - px) - pa.ex[i] * (pa.y[i] - py);
}
inline double side_of_a(const Soa& pb, int k, double px, double py) {
  return pb.ex[k] * (py - pb.y[k]) - pb.ey[k] * (px - pb.x[k]);
}

// The two-crossing overlap from the crossings (k1, i1) (entering: b's edge k1 through
// a's edge i1) and (k2, i2) (leaving), whose side values on b's edges are d1, d1n (b_k1,
// b_l1 w.r.t. a's edge line i1) and d2, d2n. Returns as assemble; sets `next` to the
// crossings' hint where it finds the overlap. A wide pair (not fits_overlap_lanes) comes
// here from the walk only, whose chains weight at most one edge each (chain_sum_short).
int two_crossings_from(std::span<const Vec2> a, std::span<const Vec2> b, Vec2 o, const Soa& pa, const Soa& pb, int k1,
                       int i1, int k2, int i2, double d1, double d1n, double d2, double d2n, std::uint16_t& next,
                       Overlap& out) {
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  const bool wide = !fits_overlap_lanes(static_cast<std::size_t>(n), static_cast<std::size_t>(m));
  // Crossing points on b's edges (same formula as the general path).
  const int l1 = (k1 + 1 == m) ? 0 : k1 + 1;
  const double t1 = d1 / (d1 - d1n);
  const double t2 = d2 / (d2 - d2n);
  const double p1x = pb.x[k1] + t1 * pb.ex[k1], p1y = pb.y[k1] + t1 * pb.ey[k1];
  const double p2x = pb.x[k2] + t2 * pb.ex[k2], p2y = pb.y[k2] + t2 * pb.ey[k2];

  // Overlap boundary: P1, b[k1+1..k2], P2, a[i2+1..i1], P1.
  // (No store into the vertex arrays here: chain_sum reloads them whole, and a scalar
  // store inside a vector just stored would defeat store-to-load forwarding.)
  const int j2 = (i2 + 1 == n) ? 0 : i2 + 1;
  const G3 g1 = piece(p1x, p1y, pb.x[l1], pb.y[l1]);
  const G3 gb = wide ? chain_sum_short(pb, m, k1, k2) : chain_sum(pb, m, k1, k2);
  const G3 g2 = piece(pb.x[k2], pb.y[k2], p2x, p2y);
  const G3 g3 = piece(p2x, p2y, pa.x[j2], pa.y[j2]);
  const G3 ga = wide ? chain_sum_short(pa, n, i2, i1) : chain_sum(pa, n, i2, i1);
  const G3 g4 = piece(pa.x[i1], pa.y[i1], p1x, p1y);
  const Vec2 p1{p1x, p1y}, p2{p2x, p2y};
  const int r = assemble(a, b, o, pa, pb, {g1, gb, g2, g3, ga, g4}, p2 - p1, 2, o + p1, o + p2, out);
  if (r == 1) next = wide ? wide_hint(k1, i1, (k2 - k1 + m) % m, (i1 - i2 + n) % n) : narrow_hint(k1, i1, k2, i2);
  return r;
}

// The walk from the last step's crossings: certify8 of overlap_batch.cpp, the same rule
// on the same entries (docs/geometry.md, "The last step's crossings"). Returns the
// overlap as two_crossings_from does where `hint` certifies, else -2.
int walk(std::span<const Vec2> a, std::span<const Vec2> b, Vec2 o, const Soa& pa, const Soa& pb,
         std::uint16_t hint, std::uint16_t& next, Overlap& out) {
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  constexpr double kTame = overlap_rules::kTameCoordinate;
  for (int i = 0; i < n; ++i)
    if (std::isnan(pa.x[i]) || std::isnan(pa.y[i])) return -2;
  for (int k = 0; k < m; ++k)
    if (std::isnan(pb.x[k]) || std::isnan(pb.y[k])) return -2;
  if (!(pa.lo_x > -kTame && pa.hi_x < kTame && pa.lo_y > -kTame && pa.hi_y < kTame && pb.lo_x > -kTame &&
        pb.hi_x < kTame && pb.lo_y > -kTame && pb.hi_y < kTame))
    return -2;
  int k1, i1, k2, i2;
  if (fits_overlap_lanes(static_cast<std::size_t>(n), static_cast<std::size_t>(m))) {
    k1 = (hint >> 3) & 7, i1 = hint & 7, k2 = (hint >> 9) & 7, i2 = (hint >> 6) & 7;
    if (k1 >= m || k2 >= m || i1 >= n || i2 >= n) return -2;
  } else {  // a wide pair's hint (lb, la of 3 cannot certify)
    k1 = hint & 15, i1 = (hint >> 4) & 15;
    const int lb = (hint >> 8) & 3, la = (hint >> 10) & 3;
    if (k1 >= m || i1 >= n || lb > 2 || la > 2) return -2;
    k2 = (k1 + lb >= m) ? k1 + lb - m : k1 + lb;
    i2 = (i1 - la < 0) ? i1 - la + n : i1 - la;
  }
  const auto nxt = [](int v, int cnt) { return v + 1 == cnt ? 0 : v + 1; };
  const int l1 = nxt(k1, m), l2 = nxt(k2, m), j1 = nxt(i1, n), j2 = nxt(i2, n);
  const double d1 = side_of_b(pa, i1, pb.x[k1], pb.y[k1]), d1n = side_of_b(pa, i1, pb.x[l1], pb.y[l1]);
  const double d2 = side_of_b(pa, i2, pb.x[k2], pb.y[k2]), d2n = side_of_b(pa, i2, pb.x[l2], pb.y[l2]);
  const double e1 = side_of_a(pb, k1, pa.x[i1], pa.y[i1]), e1n = side_of_a(pb, k1, pa.x[j1], pa.y[j1]);
  const double e2 = side_of_a(pb, k2, pa.x[i2], pa.y[i2]), e2n = side_of_a(pb, k2, pa.x[j2], pa.y[j2]);
  if (!(d1 < 0.0 && d1n > 0.0 && e1 > 0.0 && e1n < 0.0 && d2 > 0.0 && d2n < 0.0 && e2 < 0.0 && e2n > 0.0)) return -2;
  // Chains of at most two vertices: b's k1 + 1 .. k2, a's i2 + 1 .. i1.
  const int lb = (k2 - k1 + m) % m, la = (i1 - i2 + n) % n;
  if (lb > 2 || la > 2) return -2;
  const auto b_inside = [&](int k) {
    for (int i = 0; i < n; ++i)
      if (!(side_of_b(pa, i, pb.x[k], pb.y[k]) > 0.0)) return false;
    return true;
  };
  const auto a_inside = [&](int i) {
    for (int k = 0; k < m; ++k)
      if (!(side_of_a(pb, k, pa.x[i], pa.y[i]) > 0.0)) return false;
    return true;
  };
  if (lb > 0 && !(b_inside(l1) && b_inside(k2))) return -2;
  if (la > 0 && !(a_inside(j2) && a_inside(i1))) return -2;
  return two_crossings_from(a, b, o, pa, pb, k1, i1, k2, i2, d1, d1n, d2, d2n, next, out);
}

// Returns 1 (overlap, out filled), 0 (no overlap) or -1 (not the two-crossing case); sets
// `next` to the pair's next hint where it returns 1 from two crossings.
int two_crossings(std::span<const Vec2> a, std::span<const Vec2> b, Overlap& out, std::uint16_t hint,
                  std::uint16_t& next) {
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  if (n > kPairMax || m > kPairMax) return -1;
  const Vec2 o = a[0];  // local origin for round-off
  alignas(64) Soa pa, pb;
  PairMatrix pm;
#if defined(__x86_64__) && defined(__GNUC__)
  if (g_simd >= 2) {
    pair_setup_avx512(a, b, o, pa, pb, pm);
    if (pa.hi_x <= pb.lo_x || pb.hi_x <= pa.lo_x || pa.hi_y <= pb.lo_y || pb.hi_y <= pa.lo_y) return 0;
  } else if (g_simd >= 1) {
    load_avx2(a, o, pa);
    load_avx2(b, o, pb);
    if (pa.hi_x <= pb.lo_x || pb.hi_x <= pa.lo_x || pa.hi_y <= pb.lo_y || pb.hi_y <= pa.lo_y) return 0;
    pair_matrix_avx2(pa, n, pb, m, pm);
  } else
#endif
  {
    load(a, o, pa);
    load(b, o, pb, false);
    if (pa.hi_x <= pb.lo_x || pb.hi_x <= pa.lo_x || pa.hi_y <= pb.lo_y || pb.hi_y <= pa.lo_y) return 0;
    pair_matrix_base(pa, n, pb, m, pm);
  }
  // A certified hint decides before the matrices' zeros and crossing search do.
  if (hint & kOverlapHintValid) {
    const int r = walk(a, b, o, pa, pb, hint, next, out);
    if (r != -2) return r;
  }
  if (pm.zero != 0) return -1;  // a vertex exactly on an edge line: rules of the general path
  const std::uint32_t valid = (1u << n) - 1u;
  std::uint64_t xm = 0;
  for (int k = 0; k < m; ++k) {
    const int l = (k + 1 == m) ? 0 : k + 1;
    const std::uint32_t cb = pm.nb[k] ^ pm.nb[l];                                     // lines i crossed by b's edge k
    const std::uint32_t ca = (pm.na[k] ^ ((pm.na[k] >> 1) | (pm.na[k] << (n - 1)))) & valid;  // a's edges i crossing line k
    xm |= static_cast<std::uint64_t>(cb & ca) << (8 * k);
  }
  const std::uint64_t rest = xm & (xm - 1);
  // No crossing or one (containment, a round-off tie): the general chain assembly, on the
  // same side matrix (no exact zeros, so its zero masks are 0). Three or more:
  // many_crossings, which hands a tie to the general path too.
  static constexpr std::uint32_t kNoZeros[kPairMax] = {};
  const auto general = [&] { return chains_core(a, b, pa, pb, pm.db, pm.nb, kNoZeros, out) ? 1 : 0; };
  if (xm == 0 || rest == 0) return general();
  if ((rest & (rest - 1)) != 0) {
    const int r = many_crossings(a, b, o, pa, pb, pm, xm, out);
    return r >= 0 ? r : general();
  }
  const int q0 = std::countr_zero(xm), q1 = std::countr_zero(rest);
  // The entering crossing (b enters a: b_k outside line i) is P1. The other must leave,
  // and a's signs must agree (a leaves b at P1, enters at P2); else a round-off tie.
  // Which of the two bits enters is a coin toss for random pairs: select, do not branch.
  const unsigned e0 = (pm.nb[q0 >> 3] >> (q0 & 7)) & 1u;
  const unsigned e1 = (pm.nb[q1 >> 3] >> (q1 & 7)) & 1u;
  const int sw = static_cast<int>(e0) - 1;  // 0 when bit q0 enters, -1 (all ones) otherwise
  const int qe = q0 ^ ((q0 ^ q1) & sw), ql = q1 ^ ((q0 ^ q1) & sw);
  const int k1 = qe >> 3, i1 = qe & 7, k2 = ql >> 3, i2 = ql & 7;
  const unsigned ok = (e0 ^ e1) & ~(pm.na[k1] >> i1) & (pm.na[k2] >> i2) & 1u;
  if (!ok) return general();
  return two_crossings_from(a, b, o, pa, pb, k1, i1, k2, i2, pm.db[k1][i1], pm.db[(k1 + 1 == m) ? 0 : k1 + 1][i1],
                            pm.db[k2][i2], pm.db[(k2 + 1 == m) ? 0 : k2 + 1][i2], next, out);
}

}  // namespace

bool intersect_convex(std::span<const Vec2> a, std::span<const Vec2> b, Overlap& out, std::uint16_t hint,
                      std::uint16_t& next) {
  out = Overlap{};
  next = 0;
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  if (n < 3 || m < 3 || n > N || m > N) return false;
  if (!fits_overlap_lanes(static_cast<std::size_t>(n), static_cast<std::size_t>(m)))
    return intersect_chains(a, b, out, hint, has_wide_hints(a.size(), b.size()) ? &next : nullptr);
  const int r = two_crossings(a, b, out, hint, next);
  if (r >= 0) return r == 1;
  return intersect_chains(a, b, out);  // (next is still 0: only two crossings set it)
}

bool intersect_convex(std::span<const Vec2> a, std::span<const Vec2> b, Overlap& out) {
  std::uint16_t next = 0;
  return intersect_convex(a, b, out, 0, next);
}

namespace detail {
void set_overlap_simd_limit(int level) {
  const int cpu = g_simd_cpu;
  g_simd = (level < 0) ? cpu : std::min(level, cpu);
#ifdef POLYDEM_HAVE_AVX2_DISPATCH
  g_has_avx2 = g_simd >= 1;
#endif
}
int overlap_simd_level() { return g_simd; }
}  // namespace detail

bool intersect_convex_reference(std::span<const Vec2> a, std::span<const Vec2> b, Overlap& out) {
  return intersect_robust(a, b, out);
}

}  // namespace polydem
