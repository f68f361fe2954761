// Damping sweep, eight contacts per pass (damping_lanes.hpp). The contacts of one colour
// share no free grain, so their impulses are independent: lane l runs contact l with the
// operations of damp_contacts' scalar code (Eq. 5: normal impulse, then the tangential
// one on the velocities it left), including its branches as lane masks. No FMA
// (-ffp-contract=off), so each lane has the bits of the scalar code.
#include "damping_lanes.hpp"

#include <cstddef>

#include "simd_lanes.hpp"

namespace polydem {

namespace {
simd::LanesSwitch g_lanes;
}

namespace detail {
void set_damping_lanes(bool enabled) { g_lanes.allow(enabled); }
}  // namespace detail

namespace damping_lanes {

#if defined(__x86_64__) && defined(__GNUC__)
namespace {

// (simd_lanes.hpp)
POLYDEM_SIMD_WARNINGS_OFF

#define POLYDEM_LANES_TARGET __attribute__((target("avx512f"), always_inline)) inline

    struct State8 {
  __m512d vx, vy, w, px, py, im, ii, pad;  // GrainState's fields (pad: its last 8 bytes)
};

POLYDEM_LANES_TARGET void load_states(const ContactSchedule::GrainState* gs, const std::uint32_t* g, State8& s) {
  static_assert(sizeof(ContactSchedule::GrainState) == 64 && alignof(ContactSchedule::GrainState) == 64);
  __m512d r[8];
  // Each state as two 32-byte loads, not one of 64: the damping stage ran ~5 % faster
  // so (docs/performance.md, "Stores forwarded to the lanes, and other small waits").
  // Presumably a state that a pass of the previous colour has just stored is still in
  // the store queue, and this core forwards its halves to 32-byte loads but makes a
  // 64-byte load wait.
  for (int l = 0; l < 8; ++l) {
    const double* d = reinterpret_cast<const double*>(gs + g[l]);
    r[l] = _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_load_pd(d)), _mm256_load_pd(d + 4), 1);
  }
  simd::transpose8(r);
  s = {r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7]};
}

// Writes back the lanes of `m`: the free grains. A grain that is not free is never
// written (as in the scalar code): contacts of one colour, on different threads, may
// share it, and even an unchanged copy written back would be a data race. Only the first
// half of a state is written (vx, vy, w and px, unchanged): the sweep changes nothing
// else, and four rows turn into eight lanes' halves with 8 permutes, not 24.
POLYDEM_LANES_TARGET void store_states(ContactSchedule::GrainState* gs, const std::uint32_t* g, const State8& s,
                                       __mmask8 m) {
  static_assert(offsetof(ContactSchedule::GrainState, vx) == 0 && offsetof(ContactSchedule::GrainState, vy) == 8 &&
                offsetof(ContactSchedule::GrainState, w) == 16 && offsetof(ContactSchedule::GrainState, px) == 24);
  // 128-bit block k of t0 = (vx, vy) of lane 2k, of t1 the same of lane 2k + 1; t2, t3
  // the same of (w, px).
  const __m512d t0 = _mm512_unpacklo_pd(s.vx, s.vy), t1 = _mm512_unpackhi_pd(s.vx, s.vy);
  const __m512d t2 = _mm512_unpacklo_pd(s.w, s.px), t3 = _mm512_unpackhi_pd(s.w, s.px);
  // Blocks k of t0 and t2 side by side: lane 2k's half; (k = 0, 1) and (k = 2, 3).
  const __m512i lo = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0), hi = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);
  const __m512d h[4] = {_mm512_permutex2var_pd(t0, lo, t2), _mm512_permutex2var_pd(t1, lo, t3),
                        _mm512_permutex2var_pd(t0, hi, t2), _mm512_permutex2var_pd(t1, hi, t3)};
  // h[0] holds lanes 0 and 2, h[1] lanes 1 and 3, h[2] lanes 4 and 6, h[3] lanes 5 and 7.
  for (int l = 0; l < 8; ++l) {
    if (!((m >> l) & 1u)) continue;
    const __m512d v = h[(l >> 2) * 2 + (l & 1)];
    double* d = reinterpret_cast<double*>(gs + g[l]);
    _mm256_store_pd(d, (l & 2) ? _mm512_extractf64x4_pd(v, 1) : _mm512_castpd512_pd256(v));
  }
}

POLYDEM_LANES_TARGET __m512d cross8(__m512d ax, __m512d ay, __m512d bx, __m512d by) {
  return _mm512_sub_pd(_mm512_mul_pd(ax, by), _mm512_mul_pd(ay, bx));
}

// One impulse along e (damp_contacts' `impulse`) in the lanes of `on`. Returns J (+0 in
// the other lanes) and sets `term` to its energy term (+0 in the other lanes).
POLYDEM_LANES_TARGET __m512d impulse8(State8& a, State8& c, __m512d ex, __m512d ey, __m512d ai, __m512d aj,
                                      __m512d w, __m512d kk, __mmask8 on, __m512d dt, __m512d inv_dt,
                                      __m512d& term) {
  const __m512d us = _mm512_sub_pd(
      _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_sub_pd(a.vx, c.vx), ex),
                                  _mm512_mul_pd(_mm512_sub_pd(a.vy, c.vy), ey)),
                    _mm512_mul_pd(a.w, ai)),
      _mm512_mul_pd(c.w, aj));
  const __m512d J = _mm512_mul_pd(simd::negate(kk), us);
  const __m512d u = _mm512_mul_pd(us, inv_dt);
  const __m512d t = _mm512_add_pd(_mm512_mul_pd(J, u),
                                  _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(0.5), J), J), w));
  term = _mm512_maskz_mov_pd(on, t);
  const __m512d jd = _mm512_mul_pd(J, dt);
  const __m512d z = _mm512_setzero_pd();
  const __mmask8 fa = on & _mm512_cmp_pd_mask(a.im, z, _CMP_NEQ_UQ);
  const __m512d ja = _mm512_mul_pd(jd, a.im), ja_w = _mm512_mul_pd(jd, a.ii);
  a.vx = _mm512_mask_add_pd(a.vx, fa, a.vx, _mm512_mul_pd(ex, ja));
  a.vy = _mm512_mask_add_pd(a.vy, fa, a.vy, _mm512_mul_pd(ey, ja));
  a.w = _mm512_mask_add_pd(a.w, fa, a.w, _mm512_mul_pd(ai, ja_w));
  const __mmask8 fc = on & _mm512_cmp_pd_mask(c.im, z, _CMP_NEQ_UQ);
  const __m512d jc = _mm512_mul_pd(jd, c.im), jc_w = _mm512_mul_pd(jd, c.ii);
  c.vx = _mm512_mask_sub_pd(c.vx, fc, c.vx, _mm512_mul_pd(ex, jc));
  c.vy = _mm512_mask_sub_pd(c.vy, fc, c.vy, _mm512_mul_pd(ey, jc));
  c.w = _mm512_mask_sub_pd(c.w, fc, c.w, _mm512_mul_pd(aj, jc_w));
  return _mm512_maskz_mov_pd(on, J);
}

// Lane l = (x, y) of v[p[l]].
POLYDEM_LANES_TARGET void pairs8(const Vec2* v, const std::uint32_t* p, __m512d& x, __m512d& y) {
  simd::pairs8(&v[0].x, 2, p, x, y);
}

#undef POLYDEM_LANES_TARGET

__attribute__((target("avx512f"))) void sweep8_avx512(ContactSchedule::GrainState* gs, const std::uint32_t* p,
                                                       const std::uint32_t* i, const std::uint32_t* j,
                                                       const double* gamma_n, const double* gamma_t,
                                                       const Vec2* point, const Vec2* normal, ContactHistory* history,
                                                       int count, double dt_s, double inv_dt_s, double& removed) {
  // Lanes past `count` repeat lane 0's grains (loaded, never stored) with zero rates.
  std::uint32_t pad_i[8], pad_j[8], pad_p[8];
  const std::uint32_t *gi = i, *gj = j, *pk = p;
  if (count < 8) {
    for (int l = 0; l < 8; ++l) {
      const int s = l < count ? l : 0;
      pad_i[l] = i[s];
      pad_j[l] = j[s];
      pad_p[l] = p[s];
    }
    gi = pad_i, gj = pad_j, pk = pad_p;
  }
  // Points and normals by 16-byte loads, two values at once. The rates come from the
  // block's lists by vector loads: damp_contacts writes the lists before the block's first
  // pass, so for every pass but the first (and for short blocks) those stores have long
  // reached the cache.
  __m512d px, py, nrx, nry;
  pairs8(point, pk, px, py);
  pairs8(normal, pk, nrx, nry);
  const __mmask8 valid = static_cast<__mmask8>((1u << count) - 1u);
  const __m512d rn = _mm512_maskz_loadu_pd(valid, gamma_n), rt = _mm512_maskz_loadu_pd(valid, gamma_t);
  State8 a, c;
  load_states(gs, gi, a);
  load_states(gs, gj, c);
  const __m512d z = _mm512_setzero_pd(), dt = _mm512_set1_pd(dt_s), inv_dt = _mm512_set1_pd(inv_dt_s);
  const __m512d inv_sum = _mm512_add_pd(a.im, c.im);
  // `if (inv_sum == 0.0) return;`: the contacts that go on.
  const __mmask8 act = valid & _mm512_cmp_pd_mask(inv_sum, z, _CMP_NEQ_UQ);
  const __m512d lix = _mm512_sub_pd(px, a.px), liy = _mm512_sub_pd(py, a.py);
  const __m512d ljx = _mm512_sub_pd(px, c.px), ljy = _mm512_sub_pd(py, c.py);
  const __m512d tx = simd::negate(nry), ty = nrx;  // perp(n)
  const __m512d ain = cross8(lix, liy, nrx, nry), ajn = cross8(ljx, ljy, nrx, nry);
  const __m512d ait = cross8(lix, liy, tx, ty), ajt = cross8(ljx, ljy, tx, ty);
  const __m512d wn = _mm512_add_pd(_mm512_add_pd(inv_sum, _mm512_mul_pd(_mm512_mul_pd(ain, ain), a.ii)),
                                   _mm512_mul_pd(_mm512_mul_pd(ajn, ajn), c.ii));
  const __m512d wt = _mm512_add_pd(_mm512_add_pd(inv_sum, _mm512_mul_pd(_mm512_mul_pd(ait, ait), a.ii)),
                                   _mm512_mul_pd(_mm512_mul_pd(ajt, ajt), c.ii));
  const __m512d kn = _mm512_div_pd(rn, _mm512_add_pd(inv_sum, _mm512_mul_pd(_mm512_mul_pd(rn, dt), wn)));
  const __m512d kt = _mm512_div_pd(rt, _mm512_add_pd(inv_sum, _mm512_mul_pd(_mm512_mul_pd(rt, dt), wt)));
  const __mmask8 on_n = act & _mm512_cmp_pd_mask(rn, z, _CMP_GT_OQ);
  const __mmask8 on_t = act & _mm512_cmp_pd_mask(rt, z, _CMP_GT_OQ);
  __m512d term_n, term_t;
  const __m512d jn = impulse8(a, c, nrx, nry, ain, ajn, wn, kn, on_n, dt, inv_dt, term_n);
  const __m512d jt = impulse8(a, c, tx, ty, ait, ajt, wt, kt, on_t, dt, inv_dt, term_t);
  alignas(64) double tn[8], tt[8], fn[8], ft[8];
  _mm512_store_pd(tn, term_n);
  _mm512_store_pd(tt, term_t);
  _mm512_store_pd(fn, _mm512_mul_pd(jn, inv_dt));
  _mm512_store_pd(ft, _mm512_mul_pd(jt, inv_dt));
  // In contact order, as the scalar sweep adds them. A lane whose impulse did not run
  // holds +0, and x - (+0) is x bit for bit (also for x = -0), so it needs no branch.
  for (int l = 0; l < count; ++l) {
    removed -= tn[l];
    removed -= tt[l];
  }
  for (int l = 0; l < count; ++l)
    if ((act >> l) & 1u) {
      history[p[l]].fn_visc = fn[l];
      history[p[l]].ft_visc = ft[l];
    }
  store_states(gs, gi, a, valid & _mm512_cmp_pd_mask(a.im, z, _CMP_NEQ_UQ));
  store_states(gs, gj, c, valid & _mm512_cmp_pd_mask(c.im, z, _CMP_NEQ_UQ));
}

POLYDEM_SIMD_WARNINGS_ON

}  // namespace
#endif

}  // namespace damping_lanes

bool detail::damping_lanes_in_use() { return damping_lanes::available(); }

namespace damping_lanes {

bool available() { return g_lanes.on(); }

void sweep8(ContactSchedule::GrainState* gs, const std::uint32_t* p, const std::uint32_t* i, const std::uint32_t* j,
            const double* gamma_n, const double* gamma_t, const Vec2* point, const Vec2* normal,
            ContactHistory* history, int count, double dt, double inv_dt, double& removed) {
#if defined(__x86_64__) && defined(__GNUC__)
  sweep8_avx512(gs, p, i, j, gamma_n, gamma_t, point, normal, history, count, dt, inv_dt, removed);
#else
  (void)gs, (void)p, (void)i, (void)j, (void)gamma_n, (void)gamma_t, (void)point, (void)normal, (void)history;
  (void)count, (void)dt, (void)inv_dt, (void)removed;
#endif
}

}  // namespace damping_lanes
}  // namespace polydem
