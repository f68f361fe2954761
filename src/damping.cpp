#include "polydem/damping.hpp"
#include "polydem/fetch_ahead.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>

#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

#include "damping_lanes.hpp"

namespace polydem {

namespace {

typedef double D2 __attribute__((vector_size(16)));

std::size_t g_region_grains = 0;  // 0: ContactSchedule::kRegionGrains
std::size_t g_segment_pairs = 0;  // 0: ContactSchedule's own choice (a 32nd of the pairs)

}  // namespace

namespace detail {
void set_damping_region_grains(std::size_t grains) { g_region_grains = grains; }
std::size_t damping_region_grains() { return g_region_grains == 0 ? ContactSchedule::kRegionGrains : g_region_grains; }
void set_force_segment_pairs(std::size_t pairs) {
  if (pairs % ContactSchedule::kSegmentBlock != 0)  // the contacts stage runs whole blocks
    throw std::invalid_argument("force segments of " + std::to_string(pairs) + " pairs: not a multiple of " +
                                std::to_string(ContactSchedule::kSegmentBlock));
  g_segment_pairs = pairs;
}
std::size_t force_segment_pairs() { return g_segment_pairs; }
}  // namespace detail

void ContactSchedule::update(const PairList& pairs, const Grains& g) {
  const std::size_t n = g.size();
  if (n == grains_ && pairs.revision() == revision_ && pairs.size() == pair_count_ && motion_ == g.motion &&
      detail::damping_region_grains() == region_grains_ && detail::force_segment_pairs() == forced_segment_pairs_)
    return;
  grains_ = n;
  revision_ = pairs.revision();
  pair_count_ = pairs.size();
  motion_ = g.motion;
  const std::vector<std::uint64_t>& keys = pairs.keys();
  const std::size_t np = pairs.size();

  // The force order: each grain's first pair, then, counting sort in key order, its pairs
  // in segments after that pair's (its late pairs).
  forced_segment_pairs_ = detail::force_segment_pairs();
  {
    const std::size_t b = kSegmentBlock, auto_pairs = (np / 32 + b - 1) / b * b;
    segment_pairs_ = forced_segment_pairs_ != 0 ? forced_segment_pairs_ : std::clamp(auto_pairs, b, kSegmentPairs);
  }
  first_pair.assign(n, kNoPair);
  force_late_start.assign(n + 1, 0);
  const auto is_late = [this](std::uint32_t i, std::size_t p) {
    return first_pair[i] / segment_pairs_ != p / segment_pairs_;
  };
  for (std::size_t p = 0; p < np; ++p)
    for (const std::uint32_t i : {PairList::first(keys[p]), PairList::second(keys[p])}) {
      if (first_pair[i] == kNoPair)
        first_pair[i] = static_cast<std::uint32_t>(p);
      else if (is_late(i, p))
        ++force_late_start[i + 1];
    }
  for (std::size_t i = 0; i < n; ++i) force_late_start[i + 1] += force_late_start[i];
  force_late.resize(force_late_start[n]);
  {
    std::vector<std::uint32_t> fill(force_late_start.begin(), force_late_start.end() - 1);
    for (std::size_t p = 0; p < np; ++p) {
      const std::uint32_t i = PairList::first(keys[p]), j = PairList::second(keys[p]);
      if (is_late(i, p)) force_late[fill[i]++] = static_cast<std::uint32_t>(p);
      if (is_late(j, p)) force_late[fill[j]++] = static_cast<std::uint32_t>(p) | kSecond;
    }
  }

  // Greedy colouring in key order: a pair takes the lowest colour not yet used at either
  // of its free grains. Grains that are not free are never written by the sweep (zero
  // inverse mass), so pairs may share them within a colour. Pairs finding no colour
  // below kMaxColours go to the remainder, swept one by one after the colours.
  std::vector<std::uint8_t> colour(np);
  std::uint32_t count[kMaxColours + 1] = {};
  {
    std::vector<std::uint64_t> used(n, 0);
    for (std::size_t p = 0; p < np; ++p) {
      const std::uint32_t i = PairList::first(keys[p]);
      const std::uint32_t j = PairList::second(keys[p]);
      const bool fi = g.motion[i] == Motion::Free, fj = g.motion[j] == Motion::Free;
      const std::uint64_t taken = (fi ? used[i] : 0) | (fj ? used[j] : 0);
      unsigned c = static_cast<unsigned>(std::countr_one(taken));
      if (c >= kMaxColours) {
        c = kMaxColours;
      } else {
        if (fi) used[i] |= std::uint64_t(1) << c;
        if (fj) used[j] |= std::uint64_t(1) << c;
      }
      colour[p] = static_cast<std::uint8_t>(c);
      ++count[c];
    }
  }
  unsigned ncol = 0;
  while (ncol < kMaxColours && count[ncol] > 0) ++ncol;  // first fit: colours 0..ncol-1
  colours_ = ncol;
  // Colour c's place in the sweep; the remainder (kMaxColours) comes right after ncol-1.
  const auto rank = [ncol](std::uint8_t c) -> unsigned { return c == kMaxColours ? ncol : c; };

  // The colour order: colour by colour, ascending pair index within each.
  order.resize(np);
  {
    std::vector<std::uint32_t> fill(ncol + 2, 0);
    for (unsigned c = 0; c < ncol; ++c) fill[c + 1] = count[c];
    fill[ncol + 1] = count[kMaxColours];
    for (unsigned c = 0; c <= ncol; ++c) fill[c + 1] += fill[c];
    for (std::size_t p = 0; p < np; ++p) order[fill[rank(colour[p])]++] = static_cast<std::uint32_t>(p);
  }

  // Each pair's stage, walking the colour order: the first region stage, from that of its
  // latest predecessor at its free grains (last[g]) on, in whose partition its free
  // grains are in one region; the late stage when none is. The region stages alternate
  // between two partitions, the second shifted by half a region, so that a pair near a
  // region's edge in one is inside a region of the other. Bits 6-7 of the pair's colour
  // (colours use six) hold its stage.
  region_grains_ = detail::damping_region_grains();
  const std::size_t size = region_grains_;
  const auto offset = [size](unsigned st) -> std::size_t { return st % 2 == 1 ? size / 2 : 0; };
  const auto regions = [&](unsigned st) -> std::size_t { return (n + offset(st) + size - 1) / size; };
  static_assert(kMaxColours < 64 && kLateStage < 4, "a pair's colour and stage share one byte");
  const auto stage_of = [&colour](std::uint32_t p) -> unsigned { return colour[p] >> 6; };
  const auto colour_of = [&colour](std::uint32_t p) -> std::uint8_t { return colour[p] & 0x3f; };
  {
    std::vector<std::uint8_t> last(n, 0);
    for (std::uint32_t p : order) {
      const std::uint32_t i = PairList::first(keys[p]);
      const std::uint32_t j = PairList::second(keys[p]);
      const bool fi = g.motion[i] == Motion::Free, fj = g.motion[j] == Motion::Free;
      unsigned st = std::max(fi ? last[i] : 0, fj ? last[j] : 0);
      if (fi && fj)
        while (st < kLateStage && (i + offset(st)) / size != (j + offset(st)) / size) ++st;
      if (fi) last[i] = static_cast<std::uint8_t>(st);
      if (fj) last[j] = static_cast<std::uint8_t>(st);
      colour[p] = static_cast<std::uint8_t>(colour[p] | (st << 6));
    }
  }
  // A pair's region in its stage: that of its free grains (of its first grain when it has
  // none: then it has no predecessors and changes nothing).
  const auto region_of = [&](std::uint32_t p, unsigned st) -> std::size_t {
    const std::uint32_t i = PairList::first(keys[p]);
    const std::uint32_t j = PairList::second(keys[p]);
    return ((g.motion[i] != Motion::Free && g.motion[j] == Motion::Free ? j : i) + offset(st)) / size;
  };

  // The sweep's order: buckets (stage, region, colour), the late stage's by colour alone,
  // each in ascending pair index: a counting sort over the pairs in index order.
  const std::size_t ranks = ncol + 1;
  std::size_t base[kLateStage + 2] = {};
  for (unsigned st = 0; st < kLateStage; ++st) base[st + 1] = base[st] + regions(st) * ranks;
  base[kLateStage + 1] = base[kLateStage] + ranks;
  const auto bucket = [&](std::uint32_t p) -> std::size_t {
    const unsigned st = stage_of(p);
    return base[st] + (st < kLateStage ? region_of(p, st) * ranks : 0) + rank(colour_of(p));
  };
  std::vector<std::uint32_t> start(base[kLateStage + 1] + 1, 0);
  for (std::uint32_t p = 0; p < np; ++p) ++start[bucket(p) + 1];
  for (std::size_t k = 0; k + 1 < start.size(); ++k) start[k + 1] += start[k];
  late_ = start[base[kLateStage + 1]] - start[base[kLateStage]];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t p = 0; p < np; ++p) order[fill[bucket(p)]++] = p;
  }

  // Blocks of at most kBlock pairs, never straddling a bucket; the units and stages.
  block_start.clear();
  block_end.clear();
  block_colour.clear();
  unit_block.assign(1, 0);
  stage_unit.assign(1, 0);
  const auto add_blocks = [&](std::size_t k, unsigned c) {
    for (std::uint32_t s = start[k]; s < start[k + 1]; s += kBlock) {
      block_start.push_back(s);
      block_end.push_back(std::min(s + kBlock, start[k + 1]));
      block_colour.push_back(static_cast<std::uint8_t>(c == ncol ? kMaxColours : c));
    }
  };
  const auto close_unit = [&] { unit_block.push_back(static_cast<std::uint32_t>(block_start.size())); };
  const auto close_stage = [&] { stage_unit.push_back(static_cast<std::uint32_t>(unit_block.size() - 1)); };
  for (unsigned st = 0; st < kLateStage; ++st) {  // the region stages: a unit per region
    for (std::size_t r = 0; r < regions(st); ++r) {
      for (unsigned c = 0; c <= ncol; ++c) add_blocks(base[st] + r * ranks + c, c);
      close_unit();
    }
    close_stage();
  }
  // The late pairs: a stage per colour, a unit per block (the colour's blocks share no
  // free grain), then the remainder as one unit. None in a dense Voronoi packing numbered
  // row by row; empty stages cost no barrier (damp_contacts skips them).
  for (unsigned c = 0; c < ncol; ++c) {
    const std::size_t first = block_start.size();
    add_blocks(base[kLateStage] + c, c);
    for (std::size_t b = first; b < block_start.size(); ++b) unit_block.push_back(static_cast<std::uint32_t>(b + 1));
    close_stage();
  }
  add_blocks(base[kLateStage] + ncol, ncol);
  close_unit();
  close_stage();
}

namespace {
constexpr std::uint32_t kPrefetch = 16;  // contacts ahead in the block's listing (two passes)
}

double damp_contacts(Grains& g, PairList& pairs, const PairTable& table, double dt, ContactSchedule& sc,
                     bool parallel) {
  sc.update(pairs, g);
  const std::size_t n = g.size();
  const double inv_dt = 1.0 / dt;
  // Grain state of the stage, gathered once: Gear velocities r1 = v dt and w dt, centre,
  // 1/m and 1/I of free grains (0 for fixed and prescribed ones: infinite mass).
  std::vector<ContactSchedule::GrainState>& gs = sc.grain_state;
  gs.resize(n);
  const auto gather = [&](std::size_t i) {
    ContactSchedule::GrainState& s = gs[i];
    s.vx = g.lin[i][1].x;
    s.vy = g.lin[i][1].y;
    s.w = g.ang[i][1];
    s.px = g.lin[i][0].x;
    s.py = g.lin[i][0].y;
    if (g.motion[i] == Motion::Free) {
      const D2 one = {1.0, 1.0};
      const D2 mi = {g.mass[i], g.inertia[i]};
      const D2 inv = one / mi;
      s.im = inv[0];
      s.ii = inv[1];
    } else {
      s.im = s.ii = 0.0;
    }
  };
  const auto scatter = [&](std::size_t i) {
    if (g.motion[i] != Motion::Free) return;
    g.lin[i][1] = Vec2{gs[i].vx, gs[i].vy};
    g.ang[i][1] = gs[i].w;
  };

  // One block of one colour: the contacts touch distinct free grains, so the impulses of
  // a block (and of all blocks of the colour) are independent of each other.
  std::vector<double>& block_sum = sc.block_sum;
  block_sum.assign(sc.block_start.size(), 0.0);
  const bool lanes = damping_lanes::available();
  // With one material every pair has the table's one entry: the listing of the lanes then
  // skips the grains' materials (two loads that wait on the pair's key) and the lookup.
  const bool one_material = table.count() == 1;
  const ContactParams only = one_material ? table(0, 0) : ContactParams{};
  const bool ahead = fetch_ahead::on(n);
  // A region's first colour meets its pairs and grains in memory, and its colours visit
  // the pairs' data with strides (a colour's pairs are ~1 in 13 of the region's); in a
  // large sample this still pays (40,000 grains: ~165 -> ~120 ns/grain per sweep, one
  // thread, 2026-12-14). Fetch ahead of contact s of the sweep: the data of the pair
  // kPrefetch contacts on, and that pair's grain states (found through its key, which is
  // fetched 2 kPrefetch contacts on). Only loads move earlier; no result changes.
  // Always inlined: as a function of its own GCC finds it free of side effects and drops
  // the calls (a prefetch does not count as one).
  const auto fetch = [&](std::uint32_t s, std::uint32_t end) __attribute__((always_inline)) {
    if (s + 2 * kPrefetch < end) __builtin_prefetch(&pairs.keys()[sc.order[s + 2 * kPrefetch]]);
    if (s + kPrefetch < end) {
      const std::uint32_t q = sc.order[s + kPrefetch];
      const std::uint64_t key = pairs.key(q);
      __builtin_prefetch(&gs[PairList::first(key)]);
      __builtin_prefetch(&gs[PairList::second(key)]);
      __builtin_prefetch(&pairs.point[q]);
      __builtin_prefetch(&pairs.normal[q]);
      __builtin_prefetch(&pairs.history[q]);
      __builtin_prefetch(&pairs.active[q]);
    }
  };
  const auto sweep = [&](std::size_t b) {
    double removed = 0.0;
    if (lanes && sc.block_colour[b] != ContactSchedule::kMaxColours) {
      // A colour's block: eight contacts per vector pass (damping_lanes.hpp), the same
      // bits as the loop below. The block's contacts are listed first and its passes then
      // run back to back: a pass is a long chain of dependent operations (load, lever
      // arms, division, two impulses, store), and with the listing of the next pass's
      // contacts between them the core had too few of the next pass's instructions in
      // sight to start its chain while the previous one ran.
      std::uint32_t pp[ContactSchedule::kBlock], ii[ContactSchedule::kBlock], jj[ContactSchedule::kBlock];
      double gn[ContactSchedule::kBlock], gt[ContactSchedule::kBlock];
      int count = 0;
      const std::uint32_t end = sc.block_end[b];
      for (std::uint32_t s = sc.block_start[b]; s < end; ++s) {
        if (ahead) fetch(s, end);
        const std::uint32_t p = sc.order[s];
        if (!pairs.active[p]) continue;
        pp[count] = p;
        ii[count] = PairList::first(pairs.key(p));
        jj[count] = PairList::second(pairs.key(p));
        const ContactParams& cp = one_material ? only : table(g.material[ii[count]], g.material[jj[count]]);
        gn[count] = cp.gamma_n;
        gt[count] = cp.gamma_t;
        ++count;
      }
      for (int k = 0; k < count; k += 8)
        damping_lanes::sweep8(gs.data(), pp + k, ii + k, jj + k, gn + k, gt + k, pairs.point.data(),
                              pairs.normal.data(), pairs.history.data(), std::min(8, count - k), dt, inv_dt, removed);
      block_sum[b] = removed;
      return;
    }
    const std::uint32_t end = sc.block_end[b];
    for (std::uint32_t s = sc.block_start[b]; s < end; ++s) {
      if (ahead) fetch(s, end);
      const std::uint32_t p = sc.order[s];
      if (!pairs.active[p]) continue;
      const std::uint32_t i = PairList::first(pairs.key(p));
      const std::uint32_t j = PairList::second(pairs.key(p));
      ContactSchedule::GrainState& a = gs[i];
      ContactSchedule::GrainState& c = gs[j];
      const double inv_sum = a.im + c.im;
      if (inv_sum == 0.0) continue;
      const ContactParams& cp = table(g.material[i], g.material[j]);
      const Vec2 pt = pairs.point[p];
      const Vec2 li{pt.x - a.px, pt.y - a.py};
      const Vec2 lj{pt.x - c.px, pt.y - c.py};
      const Vec2 nrm = pairs.normal[p];
      const Vec2 tng = perp(nrm);
      // Lever arms and inverse masses at the contact along n and t, and the impulse per
      // unit Gear velocity k = m gamma / (1 + m gamma dt W) = gamma / (1/m + gamma dt W)
      // (no effective-mass division), both directions in one vector division.
      const double ain = cross(li, nrm), ajn = cross(lj, nrm);
      const double ait = cross(li, tng), ajt = cross(lj, tng);
      const double wn = inv_sum + ain * ain * a.ii + ajn * ajn * c.ii;
      const double wt = inv_sum + ait * ait * a.ii + ajt * ajt * c.ii;
      const D2 gam = {cp.gamma_n, cp.gamma_t};
      const D2 den = {inv_sum + cp.gamma_n * dt * wn, inv_sum + cp.gamma_t * dt * wt};
      const D2 k = gam / den;
      double jn = 0.0, jt = 0.0;
      // J = -k u dt with u dt the relative Gear velocity along e; the velocity change
      // of each grain is J/m (J l x e / I), times dt for the Gear state.
      const auto impulse = [&](Vec2 e, double ai, double aj, double w, double kk) {
        const double us = (a.vx - c.vx) * e.x + (a.vy - c.vy) * e.y + a.w * ai - c.w * aj;
        const double J = -kk * us;
        const double u = us * inv_dt;
        // Kinetic energy change of an impulse J at relative velocity u: J u + J^2 W / 2.
        removed -= J * u + 0.5 * J * J * w;
        const double jd = J * dt;
        if (a.im != 0.0) {
          a.vx += e.x * (jd * a.im);
          a.vy += e.y * (jd * a.im);
          a.w += ai * (jd * a.ii);
        }
        if (c.im != 0.0) {
          c.vx -= e.x * (jd * c.im);
          c.vy -= e.y * (jd * c.im);
          c.w -= aj * (jd * c.ii);
        }
        return J;
      };
      if (cp.gamma_n > 0.0) jn = impulse(nrm, ain, ajn, wn, k[0]);
      if (cp.gamma_t > 0.0) jt = impulse(tng, ait, ajt, wt, k[1]);
      pairs.history[p].fn_visc = jn * inv_dt;
      pairs.history[p].ft_visc = jt * inv_dt;
    }
    block_sum[b] = removed;
  };

  const auto unit = [&](std::size_t u) {
    for (std::size_t b = sc.unit_block[u]; b < sc.unit_block[u + 1]; ++b) sweep(b);
  };
  const std::size_t stages = sc.stage_unit.size() - 1;
#ifdef POLYDEM_HAVE_OPENMP
  if (parallel) {
    const std::ptrdiff_t nn = static_cast<std::ptrdiff_t>(n);
    // Each stage's units with tail stealing (tail_stealing.hpp): every thread its static
    // range, then the others' leftovers; the stages one after another.
    sc.stealing.assign(stages, omp_get_max_threads(), [&sc](std::size_t st) {
      return std::pair<std::uint64_t, std::uint64_t>{sc.stage_unit[st], sc.stage_unit[st + 1]};
    });
#pragma omp parallel
    {
#pragma omp for schedule(static)
      for (std::ptrdiff_t i = 0; i < nn; ++i) gather(static_cast<std::size_t>(i));
      const int t = omp_get_thread_num();
      for (std::size_t st = 0; st < stages; ++st) {
        if (sc.unit_block[sc.stage_unit[st]] == sc.unit_block[sc.stage_unit[st + 1]]) continue;  // no pairs
        sc.stealing.run(st, t, unit);
#pragma omp barrier
      }
#pragma omp for schedule(static) nowait  // the region's end is the barrier after the scatter
      for (std::ptrdiff_t i = 0; i < nn; ++i) scatter(static_cast<std::size_t>(i));
    }
  } else
#endif
  {
    (void)parallel;
    (void)stages;
    for (std::size_t i = 0; i < n; ++i) gather(i);
    for (std::size_t b = 0; b < sc.block_start.size(); ++b) sweep(b);
    for (std::size_t i = 0; i < n; ++i) scatter(i);
  }
  double removed = 0.0;
  for (double s : block_sum) removed += s;
  return removed;
}

}  // namespace polydem
