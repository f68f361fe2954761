// The paper's law for eight contacts per pass (law_lanes.hpp). Each lane computes, for one
// contact, the expressions of World::contacts_stage's Eq. (3) and CoulombSpringLaw::compute
// with the same IEEE operations in the same order, its selects as lane masks.
#include "polydem/law_lanes.hpp"

#include <cstddef>

#include "simd_lanes.hpp"

namespace polydem {

namespace {
simd::LanesSwitch g_lanes;
}

namespace detail {
void set_law_lanes(bool enabled) { g_lanes.allow(enabled); }
}  // namespace detail

namespace law_lanes {

#if defined(__x86_64__) && defined(__GNUC__)
namespace {

POLYDEM_SIMD_WARNINGS_OFF

#define POLYDEM_LAW_TARGET __attribute__((target("avx512f")))
#define POLYDEM_LAW_INLINE __attribute__((target("avx512f"), always_inline)) inline

// The doubles base[g[l]], lane l.
POLYDEM_LAW_INLINE __m512d load_each(const double* base, const std::uint32_t* g) {
  const auto two = [&](int l) { return _mm_loadh_pd(_mm_load_sd(base + g[l]), base + g[l + 1]); };
  const __m256d a = _mm256_insertf128_pd(_mm256_castpd128_pd256(two(0)), two(2), 1);
  const __m256d b = _mm256_insertf128_pd(_mm256_castpd128_pd256(two(4)), two(6), 1);
  return _mm512_insertf64x4(_mm512_castpd256_pd512(a), b, 1);
}

// Slots q0..q0+7 (`hit`: those that take the law, a subset of the slots that exist).
POLYDEM_LAW_TARGET void pass(const Chunk& c, std::size_t q0, __mmask8 hit, Results& out) {
  // The fields read by their offsets in doubles.
  static_assert(sizeof(Overlap) == 14 * sizeof(double) && sizeof(ContactHistory) == 3 * sizeof(double));
  static_assert(offsetof(Overlap, centroid) == 1 * sizeof(double) && offsetof(Overlap, normal) == 3 * sizeof(double) &&
                offsetof(Overlap, depth) == 5 * sizeof(double));
  static_assert(offsetof(ContactHistory, dx_t) == 0 && offsetof(ContactHistory, fn_visc) == sizeof(double));
  static_assert(sizeof(Chunk::GearRow) == 12 * sizeof(double));
  const __m512d zero = _mm512_setzero_pd();
  const std::uint32_t* const gi = c.first + q0;
  const std::uint32_t* const gj = c.second + q0;
  // The overlaps: rows of Overlap's first eight doubles, which hold all the law reads, transposed
  // (with the normal and the depth among its last six doubles, the second transpose this took
  // made a 400-grain step 0.7 % slower).
  __m512d r[8];
  for (int l = 0; l < 8; ++l) r[l] = _mm512_loadu_pd(reinterpret_cast<const double*>(c.overlap + q0 + l));
  simd::transpose8(r);
  const __m512d cx = r[1], cy = r[2], nx = r[3], ny = r[4], depth = r[5];
  // The grains: positions (row 0 of the Gear state), rates.
  __m512d pix, piy, pjx, pjy, vix, viy, vjx, vjy;
  const double* const xb = reinterpret_cast<const double*>(c.lin);
  simd::pairs8(xb, 12, gi, pix, piy);
  simd::pairs8(xb, 12, gj, pjx, pjy);
  const double* const vb = reinterpret_cast<const double*>(c.velocity);
  simd::pairs8(vb, 2, gi, vix, viy);
  simd::pairs8(vb, 2, gj, vjx, vjy);
  const __m512d wi = load_each(c.spin, gi), wj = load_each(c.spin, gj);
  // The histories: dx_t and the viscous normal force.
  __m512d dxt0, fnv;
  simd::pairs8(reinterpret_cast<const double*>(c.history), 3, c.pair + q0, dxt0, fnv);
  // The parameters: one pair of materials for all, or each lane's.
  __m512d kn, kt, mu;
  if (c.params.count == 1) {
    kn = _mm512_set1_pd(c.params.entries[0].kn);
    kt = _mm512_set1_pd(c.params.entries[0].kt);
    mu = _mm512_set1_pd(c.params.entries[0].mu);
  } else {
    alignas(64) double k[3][8];
    for (int l = 0; l < 8; ++l) {
      const ContactParams& p = c.params(c.material[gi[l]], c.material[gj[l]]);
      k[0][l] = p.kn;
      k[1][l] = p.kt;
      k[2][l] = p.mu;
    }
    kn = _mm512_load_pd(k[0]);
    kt = _mm512_load_pd(k[1]);
    mu = _mm512_load_pd(k[2]);
  }

  // Eq. (3): li = c - x_i, vi = v_i + cross(w_i, li) = v_i + (-w_i li.y, w_i li.x).
  const __m512d lix = _mm512_sub_pd(cx, pix), liy = _mm512_sub_pd(cy, piy);
  const __m512d ljx = _mm512_sub_pd(cx, pjx), ljy = _mm512_sub_pd(cy, pjy);
  const __m512d vcix = _mm512_add_pd(vix, _mm512_mul_pd(simd::negate(wi), liy));
  const __m512d vciy = _mm512_add_pd(viy, _mm512_mul_pd(wi, lix));
  const __m512d vcjx = _mm512_add_pd(vjx, _mm512_mul_pd(simd::negate(wj), ljy));
  const __m512d vcjy = _mm512_add_pd(vjy, _mm512_mul_pd(wj, ljx));
  const __m512d rx = _mm512_sub_pd(vcix, vcjx), ry = _mm512_sub_pd(vciy, vcjy);
  // The law: t = perp(n) = (-n.y, n.x), vt = dot(rel, t).
  const __m512d tx = simd::negate(ny), ty = nx;
  const __m512d vt = _mm512_add_pd(_mm512_mul_pd(rx, tx), _mm512_mul_pd(ry, ty));
  const __m512d fn = _mm512_mul_pd(kn, depth);
  const __m512d fn_total = _mm512_max_pd(_mm512_add_pd(fn, fnv), zero);  // (x > 0 ? x : 0, std::max(0.0, x))
  const __m512d trial = _mm512_add_pd(dxt0, _mm512_mul_pd(vt, _mm512_set1_pd(c.dt)));
  const __mmask8 kt_pos = _mm512_mask_cmp_pd_mask(hit, kt, zero, _CMP_GT_OQ);
  const __m512d cap = _mm512_maskz_div_pd(kt_pos, _mm512_mul_pd(mu, fn_total), kt);
  // fabs and copysign on the bits (AVX-512F has no floating-point and/or).
  const __m512i sign = _mm512_set1_epi64(static_cast<std::int64_t>(0x8000000000000000ull));
  const __m512d magnitude = _mm512_castsi512_pd(_mm512_andnot_si512(sign, _mm512_castpd_si512(trial)));
  const __mmask8 slides = _mm512_mask_cmp_pd_mask(hit, magnitude, cap, _CMP_GT_OQ);
  const __m512d capped = _mm512_castsi512_pd(_mm512_or_si512(_mm512_andnot_si512(sign, _mm512_castpd_si512(cap)),
                                                             _mm512_and_si512(sign, _mm512_castpd_si512(trial))));
  const __m512d dxt = _mm512_mask_blend_pd(slides, trial, capped);
  const __m512d loss = _mm512_maskz_mul_pd(slides, _mm512_mul_pd(kt, cap), _mm512_sub_pd(magnitude, cap));
  const __m512d ft = _mm512_mul_pd(simd::negate(kt), dxt);
  const __m512d fx = _mm512_add_pd(_mm512_mul_pd(nx, fn), _mm512_mul_pd(tx, ft));
  const __m512d fy = _mm512_add_pd(_mm512_mul_pd(ny, fn), _mm512_mul_pd(ty, ft));
  const __m512d half = _mm512_set1_pd(0.5);
  const __m512d en = _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(half, kn), depth), depth);
  const __m512d et = _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(half, kt), dxt), dxt);
  // Torques about the centres: cross(c - x, f) = l.x f.y - l.y f.x.
  const __m512d ti = _mm512_sub_pd(_mm512_mul_pd(lix, fy), _mm512_mul_pd(liy, fx));
  const __m512d tj = _mm512_sub_pd(_mm512_mul_pd(ljx, fy), _mm512_mul_pd(ljy, fx));
  // (All eight lanes: the results' rows have room for whole passes.)
  _mm512_storeu_pd(out.fx + q0, fx);
  _mm512_storeu_pd(out.fy + q0, fy);
  _mm512_storeu_pd(out.torque_i + q0, ti);
  _mm512_storeu_pd(out.torque_j + q0, tj);
  _mm512_storeu_pd(out.dx_t + q0, dxt);
  _mm512_storeu_pd(out.energy_normal + q0, en);
  _mm512_storeu_pd(out.energy_tangential + q0, et);
  _mm512_storeu_pd(out.friction_loss + q0, loss);
  out.sliding[q0 / 8] = static_cast<std::uint8_t>(slides);
}

#undef POLYDEM_LAW_TARGET
#undef POLYDEM_LAW_INLINE
POLYDEM_SIMD_WARNINGS_ON

}  // namespace
#endif

bool available() { return g_lanes.on(); }

void coulomb_spring(const Chunk& c, std::size_t n, Results& out) {
#if defined(__x86_64__) && defined(__GNUC__)
  for (std::size_t q0 = 0; q0 < n; q0 += 8) {
    const std::size_t k = n - q0 < 8 ? n - q0 : 8;
    unsigned hit = 0;
    for (std::size_t l = 0; l < k; ++l) hit |= static_cast<unsigned>(c.hit[q0 + l]) << l;
    pass(c, q0, static_cast<__mmask8>(hit), out);
  }
#else
  (void)c;
  (void)n;
  (void)out;
#endif
}

}  // namespace law_lanes
}  // namespace polydem
