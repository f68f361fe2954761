// Overlap kernel benchmark (docs/performance.md, "Overlap kernel"): polydem's
// intersect_convex against Boost.Geometry and a plain Sutherland-Hodgman clip on the
// same fixed set of random overlapping convex hexagon pairs, and a tuned clip as a
// stronger baseline.
#include <benchmark/benchmark.h>

#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include <boost/geometry.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>

#include "overlap_walk.hpp"
#include "step_scene.hpp"
#include "polydem/overlap.hpp"
#include "polydem/polygon.hpp"

namespace {

using polydem::Vec2;
namespace bg = boost::geometry;
using BPoint = bg::model::d2::point_xy<double>;
using BPoly = bg::model::polygon<BPoint>;  // clockwise, closed (Boost defaults)

struct SplitMix64 {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

using Hex = std::array<Vec2, 6>;

Hex random_hexagon(SplitMix64& r, Vec2 c) {
  // Vertices on a circle at jittered, increasing angles: convex and CCW by construction.
  const double radius = 0.8 + 0.4 * r.uniform();
  const double phase = 2.0 * std::numbers::pi * r.uniform();
  Hex h;
  for (int i = 0; i < 6; ++i) {
    const double ang = phase + (2.0 * std::numbers::pi / 6.0) * (i + 0.6 * (r.uniform() - 0.5));
    h[i] = c + Vec2{radius * std::cos(ang), radius * std::sin(ang)};
  }
  return h;
}

// Sutherland-Hodgman clip of a by the half-planes of b (baseline).
double sh_area_centroid(const Hex& a, const Hex& b, Vec2& cen) {
  Vec2 buf0[64], buf1[64];
  int cnt = 6;
  for (int i = 0; i < 6; ++i) buf0[i] = a[i];
  Vec2* in = buf0;
  Vec2* outp = buf1;
  for (int k = 0; k < 6 && cnt > 0; ++k) {
    const Vec2 q = b[k], e = b[(k + 1) % 6] - b[k];
    int oc = 0;
    for (int i = 0; i < cnt; ++i) {
      const Vec2 p0 = in[i], p1 = in[(i + 1) % cnt];
      const double d0 = polydem::cross(e, p0 - q), d1 = polydem::cross(e, p1 - q);
      if (d0 >= 0.0) outp[oc++] = p0;
      if ((d0 >= 0.0) != (d1 >= 0.0)) outp[oc++] = p0 + (p1 - p0) * (d0 / (d0 - d1));
    }
    std::swap(in, outp);
    cnt = oc;
  }
  if (cnt < 3) return 0.0;
  cen = polydem::polygon_centroid(std::span<const Vec2>(in, cnt));
  return polydem::polygon_area(std::span<const Vec2>(in, cnt));
}

// The same clip written for speed: no modulo in the loops (each edge from the previous
// vertex to the current one), each side value computed once, area and centroid in one
// shoelace pass. A second, stronger baseline: the plain version above spends much of
// its time in integer divisions.
double sh_area_centroid_tuned(const Hex& a, const Hex& b, Vec2& cen) {
  Vec2 buf0[16], buf1[16];  // a hexagon clipped by six half-planes has at most 12 vertices
  int cnt = 6;
  for (int i = 0; i < 6; ++i) buf0[i] = a[i];
  Vec2* in = buf0;
  Vec2* outp = buf1;
  for (int k = 0; k < 6 && cnt > 0; ++k) {
    const Vec2 q = b[k], e = b[k == 5 ? 0 : k + 1] - q;
    int oc = 0;
    Vec2 p0 = in[cnt - 1];
    double d0 = polydem::cross(e, p0 - q);
    for (int i = 0; i < cnt; ++i) {
      const Vec2 p1 = in[i];
      const double d1 = polydem::cross(e, p1 - q);
      if ((d0 >= 0.0) != (d1 >= 0.0)) outp[oc++] = p0 + (p1 - p0) * (d0 / (d0 - d1));
      if (d1 >= 0.0) outp[oc++] = p1;
      assert(oc <= 16);  // 12 at most for hexagons
      p0 = p1;
      d0 = d1;
    }
    std::swap(in, outp);
    cnt = oc;
  }
  if (cnt < 3) return 0.0;
  double a2 = 0.0, cx = 0.0, cy = 0.0;
  Vec2 u = in[cnt - 1];
  for (int i = 0; i < cnt; ++i) {
    const Vec2 v = in[i];
    const double c = polydem::cross(u, v);
    a2 += c;
    cx += (u.x + v.x) * c;
    cy += (u.y + v.y) * c;
    u = v;
  }
  cen = Vec2{cx, cy} / (3.0 * a2);
  return 0.5 * a2;
}

struct Pairs {
  std::vector<Hex> a, b;
  std::vector<BPoly> ba, bb;
};

BPoly to_boost(const Hex& h) {
  BPoly p;
  for (int i = 5; i >= 0; --i) p.outer().emplace_back(h[i].x, h[i].y);  // CW for Boost
  p.outer().emplace_back(h[5].x, h[5].y);
  return p;
}

const Pairs& pairs() {
  static const Pairs p = [] {
    Pairs ps;
    SplitMix64 r{12345};
    while (ps.a.size() < 4096) {
      const Hex a = random_hexagon(r, {0.0, 0.0});
      const double ang = 2.0 * std::numbers::pi * r.uniform();
      const double dist = 0.2 + 1.2 * r.uniform();
      const Hex b = random_hexagon(r, {dist * std::cos(ang), dist * std::sin(ang)});
      Vec2 c;
      const double area = sh_area_centroid(a, b, c);
      if (area <= 1e-6) continue;  // keep overlapping pairs only
      Vec2 ct;  // the two baselines must compute the same thing
      if (std::abs(sh_area_centroid_tuned(a, b, ct) - area) > 1e-12 || norm(ct - c) > 1e-9) {
        std::fprintf(stderr, "bench_overlap: the tuned Sutherland-Hodgman clip disagrees on pair %zu\n", ps.a.size());
        std::abort();
      }
      ps.a.push_back(a);
      ps.b.push_back(b);
      ps.ba.push_back(to_boost(a));
      ps.bb.push_back(to_boost(b));
    }
    return ps;
  }();
  return p;
}

void set_counters(benchmark::State& st, std::size_t n) {
  const double items = static_cast<double>(st.iterations()) * static_cast<double>(n);
  st.SetItemsProcessed(static_cast<int64_t>(items));
  st.counters["time_per_pair"] = benchmark::Counter(
      items, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// One pass of a polydem kernel over all pairs (the kernel a template argument: a direct
// call, as in the contacts stage).
using Kernel = bool (*)(std::span<const Vec2>, std::span<const Vec2>, polydem::Overlap&);
template <Kernel kernel>
double polydem_pass(const Pairs& p) {
  polydem::Overlap ov;
  double acc = 0.0;
  for (std::size_t i = 0; i < p.a.size(); ++i) {
    kernel(p.a[i], p.b[i], ov);
    acc += ov.depth + ov.centroid.x;
  }
  return acc;
}

void BM_OverlapPolydem(benchmark::State& st) {
  const Pairs& p = pairs();
  for (auto _ : st) benchmark::DoNotOptimize(polydem_pass<polydem::intersect_convex>(p));
  set_counters(st, p.a.size());
}
BENCHMARK(BM_OverlapPolydem);

// The same kernel with its run-time SIMD dispatch capped (0 = SSE2 baseline, 1 = AVX2;
// the uncapped row above uses AVX-512 when the CPU has it). Results are bit-identical
// across levels (tests/test_overlap.cpp, SimdLevelsBitIdentical); only the speed differs.
void BM_OverlapPolydemSimdCap(benchmark::State& st) {
  const Pairs& p = pairs();
  polydem::detail::set_overlap_simd_limit(static_cast<int>(st.range(0)));
  st.SetLabel("level " + std::to_string(polydem::detail::overlap_simd_level()));
  for (auto _ : st) benchmark::DoNotOptimize(polydem_pass<polydem::intersect_convex>(p));
  polydem::detail::set_overlap_simd_limit(-1);
  set_counters(st, p.a.size());
}
BENCHMARK(BM_OverlapPolydemSimdCap)->Arg(0)->Arg(1);

// The same pairs through intersect_convex_batch (eight pairs per AVX-512 pass, one per
// lane; bit-identical results), the way the contacts stage calls it: queries built and
// results consumed inside the timed loop. The label gives the share of pairs the lanes
// settled (the rest went to intersect_convex).
void BM_OverlapPolydemBatch(benchmark::State& st) {
  const Pairs& p = pairs();
  const std::size_t n = p.a.size();
  std::vector<polydem::OverlapQuery> q(n);
  std::vector<polydem::Overlap> out(n);
  std::unique_ptr<bool[]> hit(new bool[n]);
  std::size_t settled = 0;
  for (auto _ : st) {
    for (std::size_t i = 0; i < n; ++i) q[i] = {p.a[i], p.b[i]};
    settled = polydem::intersect_convex_batch(q, out.data(), hit.get());
    double acc = 0.0;
    for (std::size_t i = 0; i < n; ++i) acc += out[i].depth + out[i].centroid.x;
    benchmark::DoNotOptimize(acc);
  }
  st.SetLabel("lanes settled " + std::to_string(100 * settled / n) + " %");
  set_counters(st, n);
}
BENCHMARK(BM_OverlapPolydemBatch);

// A design option measured (overlap_walk.hpp; docs/performance.md, "A walk from the last
// step's crossings"): the pairs whose boundaries cross exactly twice, each from its two
// crossing edges known in advance, as a temporally coherent narrowphase would have them
// from the step before, against the eight-lane kernel on the same pairs. The set-up
// checks the walk against intersect_convex on every pair (area, centroid, normal, depth).
struct GuessedPairs {
  std::vector<std::vector<Vec2>> polygons;  // the pairs' polygons, two per pair (a copy)
  std::vector<polydem::OverlapQuery> q;
  std::vector<polydem::bench::CrossingGuess> guess;
  std::size_t offered = 0;
};

// The pairs of `all` (polygons 2k, 2k + 1) whose boundaries cross exactly twice, with
// their crossings, each checked against intersect_convex.
GuessedPairs guess_pairs(std::vector<std::vector<Vec2>> all) {
  GuessedPairs out;
  out.offered = all.size() / 2;
  for (std::size_t k = 0; k + 1 < all.size(); k += 2) {
    const std::span<const Vec2> a = all[k], b = all[k + 1];
    const polydem::bench::CrossingGuess c = polydem::bench::find_crossings(a, b);
    if (c.k1 < 0) continue;
    polydem::Overlap walk, full;
    const bool hit = polydem::intersect_convex(a, b, full);
    if (!polydem::bench::overlap_from_guess(a, b, c, walk)) {
      // The walk leaves only short chords to the full kernel; anything else it refuses
      // with the right crossings is a fault of the walk.
      if (hit && norm2(full.chord) < polydem::kContactLengthFloor * polydem::kContactLengthFloor * full.area) continue;
      std::fprintf(stderr, "bench_overlap: the walk refuses pair %zu with its own crossings\n", k / 2);
      std::abort();
    }
    // Tolerances from the kernel's own round-off, not the walk's: its Green sums are taken
    // about an origin at distance ~R from the overlap (the polygons' size), so its centroid
    // carries ~eps R^3 / area and its area ~eps R^2 (pair 638 of the hexagons: 1.4e-12 and
    // 5e-13 relative; the walk, about P1, has its centroid within an ulp of the exact one
    // and its area within 6e-15).
    // 64 eps covers the sums' terms.
    double r = 0.0;
    for (const Vec2& v : a) r = std::max(r, norm(v - a[0]));
    for (const Vec2& v : b) r = std::max(r, norm(v - a[0]));
    const double eps = 64 * std::numeric_limits<double>::epsilon();
    const double tol_area = eps * r * r, tol_centroid = eps * r * r * r / full.area;
    if (!hit || std::abs(walk.area - full.area) > tol_area || norm(walk.centroid - full.centroid) > tol_centroid ||
        norm(walk.normal - full.normal) > tol_centroid / r || std::abs(walk.depth - full.depth) > tol_centroid) {
      std::fprintf(stderr, "bench_overlap: the walk disagrees with intersect_convex on pair %zu\n", k / 2);
      std::abort();
    }
    out.guess.push_back(c);
    out.polygons.push_back(std::move(all[k]));
    out.polygons.push_back(std::move(all[k + 1]));
  }
  for (std::size_t k = 0; k + 1 < out.polygons.size(); k += 2) out.q.push_back({out.polygons[k], out.polygons[k + 1]});
  return out;
}

// The benchmark's random hexagons (large overlaps: long chains).
const GuessedPairs& guessed_hexagons() {
  static const GuessedPairs g = [] {
    std::vector<std::vector<Vec2>> all;
    const Pairs& p = pairs();
    for (std::size_t i = 0; i < p.a.size(); ++i) {
      all.emplace_back(p.a[i].begin(), p.a[i].end());
      all.emplace_back(p.b[i].begin(), p.b[i].end());
    }
    return guess_pairs(std::move(all));
  }();
  return g;
}

// The contacts of the 400-grain step benchmark's packing (BM_Step/20, step_scene.hpp)
// after its settling whose polygons' vertex counts n, m pass `keep`.
template <class Keep>
GuessedPairs step_contact_pairs(Keep keep) {
  const auto w = polydem::bench::make_step_world({});
  std::vector<std::vector<Vec2>> all;
  for (std::size_t p = 0; p < w->pairs.size(); ++p) {
    if (!w->pairs.active[p]) continue;
    const auto a = w->grains.world(polydem::PairList::first(w->pairs.key(p)));
    const auto b = w->grains.world(polydem::PairList::second(w->pairs.key(p)));
    if (!keep(a.size(), b.size())) continue;
    all.emplace_back(a.begin(), a.end());
    all.emplace_back(b.begin(), b.end());
  }
  return guess_pairs(std::move(all));
}

// Those with at most 8 vertices each (the lanes' pairs): the overlaps the step evaluates,
// ~0.05 % of a grain deep, so the chains are short.
const GuessedPairs& guessed_step_pairs() {
  static const GuessedPairs g = step_contact_pairs(polydem::fits_overlap_lanes);
  return g;
}

// Those with a polygon of 9..16 vertices (~5 % of them: the wide pairs, which batch_wide
// takes where they have a hint; docs/performance.md, "Wide pairs in vector lanes").
const GuessedPairs& guessed_wide_step_pairs() {
  static const GuessedPairs g = step_contact_pairs(polydem::has_wide_hints);
  return g;
}

template <const GuessedPairs& (*set)()>
void BM_OverlapWalk(benchmark::State& st) {
  const GuessedPairs& g = set();
  const std::size_t n = g.q.size();
  polydem::Overlap ov;
  for (auto _ : st) {
    double acc = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      polydem::bench::overlap_from_guess(g.q[i].a, g.q[i].b, g.guess[i], ov);
      acc += ov.depth + ov.centroid.x;
    }
    benchmark::DoNotOptimize(acc);
  }
  st.SetLabel(std::to_string(n) + " of " + std::to_string(g.offered) + " pairs");
  set_counters(st, n);
}
BENCHMARK(BM_OverlapWalk<guessed_hexagons>);
BENCHMARK(BM_OverlapWalk<guessed_step_pairs>);

// The eight-lane kernel on the same pairs; hinted: with each pair's hint from a first
// call, so that the passes start from the pairs' crossings (docs/geometry.md, "The last
// step's crossings"), as in the step.
template <const GuessedPairs& (*set)(), bool hinted>
void BM_OverlapPolydemBatchOnWalkPairs(benchmark::State& st) {
  const GuessedPairs& g = set();
  const std::size_t n = g.q.size();
  std::vector<polydem::Overlap> out(n);
  std::unique_ptr<bool[]> hit(new bool[n]);
  std::vector<std::uint16_t> hint(n), next(n);
  if (hinted) polydem::intersect_convex_batch(g.q, out.data(), hit.get(), nullptr, nullptr, hint.data());
  for (auto _ : st) {
    polydem::intersect_convex_batch(g.q, out.data(), hit.get(), nullptr, hinted ? hint.data() : nullptr, next.data());
    double acc = 0.0;
    for (std::size_t i = 0; i < n; ++i) acc += out[i].depth + out[i].centroid.x;
    benchmark::DoNotOptimize(acc);
  }
  set_counters(st, n);
}
BENCHMARK(BM_OverlapPolydemBatchOnWalkPairs<guessed_hexagons, false>);
BENCHMARK(BM_OverlapPolydemBatchOnWalkPairs<guessed_step_pairs, false>);
BENCHMARK(BM_OverlapPolydemBatchOnWalkPairs<guessed_hexagons, true>);
BENCHMARK(BM_OverlapPolydemBatchOnWalkPairs<guessed_step_pairs, true>);
BENCHMARK(BM_OverlapPolydemBatchOnWalkPairs<guessed_wide_step_pairs, false>);
BENCHMARK(BM_OverlapPolydemBatchOnWalkPairs<guessed_wide_step_pairs, true>);

// The wide pairs one at a time through intersect_convex with their hints (the scalar
// walk), against the sixteen-vertex lanes above.
void BM_OverlapWideOneByOneHinted(benchmark::State& st) {
  const GuessedPairs& g = guessed_wide_step_pairs();
  const std::size_t n = g.q.size();
  std::vector<polydem::Overlap> out(n);
  std::vector<std::uint16_t> hint(n), next(n);
  std::unique_ptr<bool[]> hit(new bool[n]);
  polydem::intersect_convex_batch(g.q, out.data(), hit.get(), nullptr, nullptr, hint.data());
  for (auto _ : st) {
    double acc = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      polydem::intersect_convex(g.q[i].a, g.q[i].b, out[i], hint[i], next[i]);
      acc += out[i].depth + out[i].centroid.x;
    }
    benchmark::DoNotOptimize(acc);
  }
  set_counters(st, n);
}
BENCHMARK(BM_OverlapWideOneByOneHinted);

// The robust reference path (both side matrices, clipped-edge Green sums), for scale.
void BM_OverlapPolydemReference(benchmark::State& st) {
  const Pairs& p = pairs();
  for (auto _ : st) benchmark::DoNotOptimize(polydem_pass<polydem::intersect_convex_reference>(p));
  set_counters(st, p.a.size());
}
BENCHMARK(BM_OverlapPolydemReference);

// One pass of a Sutherland-Hodgman baseline over all pairs.
using Clip = double (*)(const Hex&, const Hex&, Vec2&);
template <Clip clip>
void sh_benchmark(benchmark::State& st) {
  const Pairs& p = pairs();
  for (auto _ : st) {
    double acc = 0.0;
    for (std::size_t i = 0; i < p.a.size(); ++i) {
      Vec2 c;
      acc += clip(p.a[i], p.b[i], c) + c.x;
    }
    benchmark::DoNotOptimize(acc);
  }
  set_counters(st, p.a.size());
}
void BM_OverlapSutherlandHodgman(benchmark::State& st) { sh_benchmark<sh_area_centroid>(st); }
BENCHMARK(BM_OverlapSutherlandHodgman);
void BM_OverlapSutherlandHodgmanTuned(benchmark::State& st) { sh_benchmark<sh_area_centroid_tuned>(st); }
BENCHMARK(BM_OverlapSutherlandHodgmanTuned);

void BM_OverlapBoostGeometry(benchmark::State& st) {
  const Pairs& p = pairs();
  std::vector<BPoly> res;
  for (auto _ : st) {
    double acc = 0.0;
    for (std::size_t i = 0; i < p.ba.size(); ++i) {
      res.clear();
      bg::intersection(p.ba[i], p.bb[i], res);
      for (const BPoly& r : res) {
        BPoint c(0.0, 0.0);
        bg::centroid(r, c);
        acc += bg::area(r) + c.x();
      }
    }
    benchmark::DoNotOptimize(acc);
  }
  set_counters(st, p.ba.size());
}
BENCHMARK(BM_OverlapBoostGeometry);

}  // namespace
