#include "polydem/world.hpp"

#include "polydem/law_lanes.hpp"

#include "polydem/block_ops.hpp"
#include "polydem/damping.hpp"
#include "polydem/fetch_ahead.hpp"
#include "polydem/gear_lanes.hpp"
#include "polydem/sincos.hpp"
#include "polydem/tail_stealing.hpp"

#include <algorithm>
#include <atomic>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

namespace polydem {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Partial sums over fixed blocks of pairs: the block partition does not depend on the
// number of threads, and blocks are summed in order, so every total is bit-identical
// whatever the thread count.
constexpr std::size_t kBlock = 256;
static_assert(ContactSchedule::kSegmentBlock == kBlock, "the force order's segments are whole blocks");
// Pairs for the vector lanes whose overlaps are computed together (intersect_convex_batch)
// before their forces; a chunk holds up to four times as many in all: the pairs with more
// than 8 vertices (5 % of the pairs of the benchmark packings) and, without fetching ahead,
// those added until the wide ones among them fill a pass of their lanes.
constexpr std::size_t kOverlapChunk = 32;
constexpr std::size_t kChunkCapacity = 4 * kOverlapChunk;
constexpr std::size_t kLanes = 8;  // pairs per pass of intersect_convex_batch
// Grain g's force and torque plus (add_force) or minus a contact's force f at point c,
// on raw arrays (World::contacts_stage keeps them in locals; World::add_force_to).
using GearState = std::array<Vec2, gear::kOrder>;
inline void add_force(Vec2* force, double* torque, const GearState* lin, std::uint32_t g, Vec2 f, Vec2 c) {
  force[g] += f;
  torque[g] += cross(c - lin[g][0], f);
}
inline void subtract_force(Vec2* force, double* torque, const GearState* lin, std::uint32_t g, Vec2 f, Vec2 c) {
  force[g] -= f;
  torque[g] -= cross(c - lin[g][0], f);
}
// Grains whose rotations the predictor forms together (sincos_block), and whose divisions
// the predictor and the corrector take together (block_ops.hpp).
constexpr std::ptrdiff_t kRotationBlock = 64;

// Prefetches the second grains of pairs [from, to) for the contacts stage: their
// vertices, position and rates (velocity, spin) lie a row of the sample away from the
// first grains' and would miss the caches in a large sample (polydem/fetch_ahead.hpp).
// Always inlined: GCC drops calls to a function it finds free of side effects, and a
// prefetch does not count.
__attribute__((always_inline)) inline void fetch_second_grains(const Grains& g, const PairList& pairs,
                                                               const Vec2* velocity, const double* spin,
                                                               std::size_t from, std::size_t to) {
  for (std::size_t p = from; p < to; ++p) {
    const std::uint32_t j = PairList::second(pairs.key(p));
    const std::span<const Vec2> w = g.world(j);
    if (!w.empty()) {  // first and last vertex: a grain's vertices span two cache lines
      __builtin_prefetch(w.data());
      __builtin_prefetch(&w.back());
    }
    __builtin_prefetch(&g.lin[j]);
    __builtin_prefetch(velocity + j);
    __builtin_prefetch(spin + j);
  }
}

// f(b) for the blocks b < n of a stage whose blocks write only their own results (or, in
// the contacts stage, the forces of grains no other block writes: the force order): on the
// threads with tail stealing (tail_stealing.hpp: each thread its static range, then the
// others' leftovers), so that a slower core does not hold up the faster one. The ranges are
// planned before the region opens, so its only barrier is the one at its end.
// `#pragma omp parallel for if (false)` still enters the OpenMP runtime (a team of one);
// below WorldSettings::parallel_min_grains the loop runs as a plain loop instead.
template <class F>
inline void for_blocks(std::ptrdiff_t n, bool parallel, TailStealing& ts, F&& f) {
#ifdef POLYDEM_HAVE_OPENMP
  if (parallel) {
    ts.assign(1, omp_get_max_threads(), [n](std::size_t) {
      return std::pair<std::uint64_t, std::uint64_t>{0, static_cast<std::uint64_t>(n)};
    });
#pragma omp parallel
    ts.run(0, omp_get_thread_num(), [&f](std::size_t b) { f(static_cast<std::ptrdiff_t>(b)); });
    return;
  }
#endif
  (void)ts;
  (void)parallel;
  for (std::ptrdiff_t b = 0; b < n; ++b) f(b);
}

// f(i) for i < n, each index writing only its own results (the per-grain passes):
// for_blocks over 32 chunks per thread, thread t's chunks cutting the range schedule(static)
// gives it (so the caches keep their grains from stage to stage), so that a slower core
// hands over chunks of its tail.
template <class F>
inline void for_index(std::ptrdiff_t n, bool parallel, TailStealing& ts, F&& f) {
#ifdef POLYDEM_HAVE_OPENMP
  if (parallel) {
    constexpr std::ptrdiff_t kChunks = 32;
    const std::ptrdiff_t team = omp_get_max_threads();
    for_blocks(kChunks * team, true, ts, [&f, n, team](std::ptrdiff_t b) {
      // Chunk b: piece b % kChunks of thread b / kChunks's static range (libgomp's split:
      // the first n % team threads one index more).
      const std::ptrdiff_t owner = b / kChunks, piece = b % kChunks;
      const std::ptrdiff_t q = n / team, r = n % team;
      const std::ptrdiff_t lo = owner * q + std::min(owner, r), len = q + (owner < r ? 1 : 0);
      const std::ptrdiff_t end = lo + len * (piece + 1) / kChunks;
      for (std::ptrdiff_t i = lo + len * piece / kChunks; i < end; ++i) f(i);
    });
    return;
  }
#endif
  (void)parallel;
  (void)ts;
  for (std::ptrdiff_t i = 0; i < n; ++i) f(i);
}

// Sums over the grains in fixed blocks of kSumBlock grains: each block in index order,
// then the blocks in order, so the additions are the same for any thread count. The
// blocks run on the threads with the static partition of the other grain passes: a
// serial pass would pull every grain's Gear state into one core's cache, and the next
// step's predictor on the other thread would then have to fetch its half back (this
// made the two-thread predictor no faster than one thread at 40,000 grains).
constexpr std::size_t kSumBlock = 1024;
template <std::size_t K, class F>
std::array<double, K> blocked_sums(std::size_t n, bool parallel, TailStealing& ts, F&& add) {
  const std::size_t nb = (n + kSumBlock - 1) / kSumBlock;
  std::vector<std::array<double, K>> part(nb);
  for_index(static_cast<std::ptrdiff_t>(nb), parallel, ts, [&](std::ptrdiff_t b) {
    std::array<double, K> acc{};
    const std::size_t end = std::min(n, (static_cast<std::size_t>(b) + 1) * kSumBlock);
    for (std::size_t i = static_cast<std::size_t>(b) * kSumBlock; i < end; ++i) add(i, acc);
    part[b] = acc;
  });
  std::array<double, K> total{};
  for (const auto& a : part)
    for (std::size_t k = 0; k < K; ++k) total[k] += a[k];
  return total;
}

}  // namespace

World::World(Grains g, std::vector<Material> materials, WorldSettings settings)
    : World(std::move(g), std::move(materials), std::move(settings), KeepState{}) {
  initialize_accelerations();
  refresh_energies();
}

World::World(Grains g, std::vector<Material> materials, WorldSettings settings, KeepState)
    : grains(std::move(g)),
      settings_(std::move(settings)),
      materials_(std::move(materials)),
      table_(materials_),
      law_(make_contact_law(settings_.contact_law)) {
  if (!(settings_.dt > 0.0) || !std::isfinite(settings_.dt))
    throw std::invalid_argument("time step must be positive and finite");
  if (materials_.empty()) throw std::invalid_argument("at least one material is needed");
  for (const Material& m : materials_)
    if (const MaterialRangeError e = material_range_error(m))
      throw std::invalid_argument("material '" + m.name + "': " + e.key + " " + e.reason);
  if (!WorldSettings::overlap_fraction_in_range(settings_.max_overlap_fraction))
    throw std::invalid_argument("max_overlap_fraction must be in (0, 1]");
  for (std::uint16_t m : grains.material)
    if (m >= materials_.size()) throw std::invalid_argument("grain refers to an undefined material");
  broadphase.skin = settings_.skin;
  grains.shrink_to_fit();  // the grains never change in number (grains.hpp)
}

double World::critical_time_step() const {
  double kmax = 0.0;
  for (unsigned a = 0; a < table_.count(); ++a)
    for (unsigned b = 0; b < table_.count(); ++b) kmax = std::max(kmax, table_(a, b).kn);
  double mmin = std::numeric_limits<double>::max();
  for (std::size_t i = 0; i < grains.size(); ++i)
    if (grains.motion[i] == Motion::Free) mmin = std::min(mmin, grains.mass[i]);
  if (kmax <= 0.0 || mmin == std::numeric_limits<double>::max()) return std::numeric_limits<double>::infinity();
  return 2.0 / std::sqrt(2.0 * kmax / mmin);
}

void World::step() {
  auto t0 = Clock::now();
  // The predictor's pass also refreshes the world vertices, clears the forces and checks
  // the Verlet skin.
  const bool rebuild = predict();
  profile.predict += seconds_since(t0);

  t0 = Clock::now();
  if (rebuild) {
    broadphase.rebuild(grains, pairs, parallel());
    apart_.reset_motions();  // measured from the new build
  }
  profile.broadphase += seconds_since(t0);

  t0 = Clock::now();
  contacts_stage(true);
  profile.contacts += seconds_since(t0);

  t0 = Clock::now();
  accumulate_stage();
  profile.accumulate += seconds_since(t0);

  t0 = Clock::now();
  external_stage();
  profile.external += seconds_since(t0);

  t0 = Clock::now();
  correct();
  profile.correct += seconds_since(t0);

  t0 = Clock::now();
  dissipate();
  account_work();  // and the kinetic energies of the new state, in the same pass
  profile.damping += seconds_since(t0);

  time += settings_.dt;
  ++step_count;
  ++profile.steps;
}

bool World::predict() {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(grains.size());
  const bool listed = broadphase.has_list(grains);
  std::atomic<bool> moved{!listed};  // a logical or: the same whichever thread sets it
  start_position_.resize(grains.size());
  start_angle_.resize(grains.size());
  step_.vec.resize(grains.size());
  step_.rot.resize(grains.size());
  apart_.resize_motions(grains.size());
  // One pass over blocks of grains: start state for the work books, Taylor predictor, the
  // predicted rates for the contacts stage, world vertices, cleared force (all independent
  // per grain), the Verlet check (Broadphase::moved_too_far). The rotations' sines and
  // cosines of a block are formed together, in vector lanes (sincos_block: the same bits
  // as one grain at a time), and so are the rates' divisions by dt and the roots of the
  // Verlet check (block_ops.hpp: one grain at a time they waited on the divider), and the
  // world vertices, four per pass (place_vertices_block; a vertex at a time, as two-lane
  // operations behind a call per grain, they made this stage ~55 % slower at 400 grains).
  const std::ptrdiff_t nb = (n + kRotationBlock - 1) / kRotationBlock;
  for_index(nb, parallel(), stealing_, [this, n, listed, &moved](std::ptrdiff_t b) {
    const std::ptrdiff_t i0 = b * kRotationBlock, i1 = std::min(n, i0 + kRotationBlock);
    const std::size_t len = static_cast<std::size_t>(i1 - i0);
    double phi[kRotationBlock] = {}, sn[kRotationBlock], cs[kRotationBlock];  // (= {}: GCC cannot see phi filled)
    for (std::ptrdiff_t i = i0; i < i1; ++i) {
      start_position_[i] = grains.lin[i][0];
      start_angle_[i] = grains.ang[i][0];
      // Fixed and prescribed grains carry zero higher derivatives, so the Taylor
      // predictor moves them exactly along their prescribed motion. (In vector lanes,
      // a grain's derivatives in one register as the corrector has them, the predictor
      // was 2-5 % slower: gear_lanes.hpp.)
      gear::predict(grains.lin[i]);
      gear::predict(grains.ang[i]);
      phi[i - i0] = grains.ang[i][0];
    }
    store_rates(static_cast<std::size_t>(i0), static_cast<std::size_t>(i1));
    sincos_block(phi, sn, cs, len);
    bool far = false;
    double shift[kRotationBlock];  // the translations since the build, squared, then their roots
    grains.update_world_block(static_cast<std::size_t>(i0), static_cast<std::size_t>(i1), cs, sn);
    for (std::ptrdiff_t i = i0; i < i1; ++i) {
      grains.force[i] = Vec2{};
      grains.torque[i] = 0.0;
      if (listed) shift[i - i0] = broadphase.translation2(grains, static_cast<std::size_t>(i));
    }
    if (listed) {
      sqrt_block(shift, len);
      for (std::ptrdiff_t i = i0; i < i1; ++i) {
        const double moved = broadphase.motion_of(shift[i - i0], grains, static_cast<std::size_t>(i));
        apart_.set_motion(static_cast<std::size_t>(i), moved);
        far |= broadphase.too_far(moved);
      }
    }
    if (far) moved.store(true, std::memory_order_relaxed);
  });
  return moved.load(std::memory_order_relaxed);
}

void World::store_rates(std::size_t i0, std::size_t i1) {
  static_assert(sizeof(Vec2) == 2 * sizeof(double), "a Vec2 array is its components, x and y interleaved");
  if (i1 <= i0) return;
  // (Read from the states at their own width: the predictor has just stored them.)
  divide_strided_pairs_block(&grains.lin[i0][1].x, sizeof(grains.lin[0]) / sizeof(double), settings_.dt,
                             &step_.vec[i0].x, i1 - i0);
  divide_strided_block(&grains.ang[i0][1], sizeof(grains.ang[0]) / sizeof(double), settings_.dt, &step_.rot[i0],
                       i1 - i0);
}

void World::clear_forces() {
  std::fill(grains.force.begin(), grains.force.end(), Vec2{});
  std::fill(grains.torque.begin(), grains.torque.end(), 0.0);
}

void World::initialize_accelerations() {
  // Forces at the current state, without advancing the contact history or the books.
  clear_forces();
  grains.update_world_all(parallel());
  if (broadphase.needs_rebuild(grains)) broadphase.rebuild(grains, pairs);
  const std::vector<ContactHistory> history = pairs.history;
  const std::vector<std::uint8_t> active = pairs.active;
  const Energies books = energies;
  step_.vec.resize(grains.size());
  step_.rot.resize(grains.size());
  store_rates(0, grains.size());
  contacts_stage(false);
  accumulate_stage();
  external_stage();
  pairs.history = history;
  pairs.active = active;
  // Keep the stored elastic energy of the initial state; restore the cumulative books.
  const double en = energies.elastic_normal, et = energies.elastic_tangential;
  energies = books;
  energies.elastic_normal = en;
  energies.elastic_tangential = et;
  const double h = 0.5 * settings_.dt * settings_.dt;
  for (std::size_t i = 0; i < grains.size(); ++i) {
    if (grains.motion[i] != Motion::Free) continue;
    grains.lin[i][2] = grains.force[i] / grains.mass[i] * h;
    grains.ang[i][2] = grains.torque[i] / grains.inertia[i] * h;
    for (int k = 3; k < gear::kOrder; ++k) {
      grains.lin[i][k] = Vec2{};
      grains.ang[i][k] = 0.0;
    }
  }
}

void World::contacts_stage(bool step_path) {
  const std::size_t np = pairs.size();
  const std::size_t nb = (np + kBlock - 1) / kBlock;
  blocks_.assign(nb, BlockSums{});
  bad_overlap_.assign(nb, std::uint32_t(-1));
  const double dt = settings_.dt;
  const double frac = settings_.max_overlap_fraction;
  if (record_contacts) records.assign(np, ContactRecord{});
  const bool ahead = fetch_ahead::on(grains.size());
  // Each grain sums its contacts' forces in key order (ContactSchedule, the force order).
  // The forces are added here, while the pair is at hand, instead of in a second pass over
  // every pair. On one thread the pairs run in key order: all of them. On threads, each
  // segment of pairs runs in order on one thread, which adds the forces of the grains
  // whose home it is; the accumulate stage adds the late pairs' after it. (A team of one
  // runs the segments in order: tail_stealing.hpp.)
#ifdef POLYDEM_HAVE_OPENMP
  const bool serial = !parallel() || omp_get_max_threads() == 1;
#else
  const bool serial = true;
#endif
  late_forces_ = !serial;
  if (!serial) schedule_.update(pairs, grains);
  // One segment of every block on one thread; on threads the schedule's (whole blocks:
  // kSegmentBlock == kBlock, and the testing hook takes multiples of it only).
  const std::size_t seg_blocks = serial ? std::max<std::size_t>(nb, 1) : schedule_.segment_pairs() / kBlock;
  const std::size_t ns = (nb + seg_blocks - 1) / seg_blocks;
  const std::uint32_t* const first_pair = schedule_.first_pair.data();
  // x'/dt and phi'/dt of the predicted state (store_rates).
  const Vec2* const velocity = step_.vec.data();
  const double* const spin = step_.rot.data();
  // Pairs proven apart (apart_pairs.hpp) are left out on the step's own call, whose
  // predictor has measured the motions.
  if (step_path) apart_.begin_step(np, pairs.revision(), broadphase.rebuild_count(), broadphase.skin);
  const bool leave_out = step_path && detail::leave_out_apart_pairs();

  // The blocks' sweep for the law's type: through CoulombSpringLaw (final, defined in its
  // header) the call is inlined, which keeps the law's result in registers (its call
  // through the interface cost the step ~2-3 %); another law goes through the interface.
  // The same operations either way.
  const auto sweep = [&](const auto& law) {
    // The blocks [b0, b1) of one segment, whose first pair is `home`. Their pairs go through
    // the kernel in chunks (intersect_convex_batch, eight per vector pass, bit-identical to
    // intersect_convex pair by pair), then through the law pair by pair in key order. A
    // chunk runs across the blocks of its segment and holds kOverlapChunk pairs for the
    // lanes (and any for the general path, up to kChunkCapacity in all) so that only the
    // segment's last pass has empty lanes (and a chunk filled up by the general path's
    // pairs, where more than half of them take it); the sums stay per block, each in key
    // order.
    const auto segment = [&](std::size_t b0, std::size_t b1) {
      const std::size_t home = b0 * kBlock, stop = std::min(np, b1 * kBlock);
      std::size_t sb = b0;  // the block of the running sums
      BlockSums s;
      const auto close_sums = [&](std::size_t next) {
        blocks_[sb].en = s.en;
        blocks_[sb].et = s.et;
        blocks_[sb].fric = s.fric;
        s = BlockSums{};
        sb = next;
      };
      // The pair loop's arrays and settings, as locals: the lambdas capture by reference,
      // and the loop stores bytes (the contacts' states), which may alias anything, so
      // GCC loaded every captured value and every array's address again for each pair.
      const std::uint64_t* const keys = pairs.keys().data();
      std::uint16_t* const hints = pairs.hint.data();
      std::uint8_t* const active = pairs.active.data();
      ContactHistory* const history = pairs.history.data();
      Vec2* const pair_force = pairs.force.data();
      Vec2* const pair_point = pairs.point.data();
      Vec2* const pair_normal = pairs.normal.data();
      const GearState* const lin = grains.lin.data();
      Vec2* const force = grains.force.data();
      double* const torque = grains.torque.data();
      const double* const radius = grains.radius.data();
      const auto* const material = grains.material.data();
      const PairTable::View params = table_.view();
      const bool on_step = step_path, one_thread = serial, recording = record_contacts;
      const Vec2* const vel = velocity;
      const double* const spin_rate = spin;
      const double step_dt = dt, overlap_frac = frac;
      OverlapQuery query[kChunkCapacity];
      Overlap overlap[kChunkCapacity];
      bool overlapping[kChunkCapacity];
      std::uint32_t index[kChunkCapacity], first[kChunkCapacity], second[kChunkCapacity];
      std::uint16_t hint_in[kChunkCapacity], hint_out[kChunkCapacity];
      // The paper's law in vector lanes (law_lanes.hpp; not where the contacts are
      // recorded: the records hold the scalar law's whole ContactResult).
      const bool in_lanes =
          std::is_same_v<std::decay_t<decltype(law)>, CoulombSpringLaw> && !recording && law_lanes::available();
      static_assert(law_lanes::Results::kCapacity >= kChunkCapacity && kChunkCapacity % law_lanes::kWidth == 0);
      law_lanes::Results lr;
      for (std::size_t c0 = home; c0 < stop;) {
        // The chunk: the next pairs not proven apart. A pair proven apart is left as the
        // step that formed its proof left it, not in contact and without history, which
        // is what the kernel would find again ("Pairs proven apart").
        // Past kOverlapChunk pairs for the lanes, a chunk with wide pairs (has_wide_hints)
        // goes on until they fill a pass of their own (or the chunk's room runs short),
        // and it always ends with whole passes of the narrow lanes. (Not where the pairs'
        // grains are fetched ahead: those chunks are of fixed size.)
        std::size_t nq = 0, for_lanes = 0, for_wide = 0, c1 = c0;
        const auto more = [&] {
          if (for_lanes < kOverlapChunk || for_lanes % kLanes != 0) return true;
          return !ahead && for_wide % kLanes != 0 && nq + 2 * kLanes <= kChunkCapacity;
        };
        for (; c1 < stop && nq < kChunkCapacity && more(); ++c1) {
          const std::uint32_t i = PairList::first(keys[c1]), j = PairList::second(keys[c1]);
          if (leave_out && apart_.left_out(c1, i, j)) {
            ++blocks_[c1 / kBlock].left_apart;
            continue;
          }
          index[nq] = static_cast<std::uint32_t>(c1);
          first[nq] = i;
          second[nq] = j;
          query[nq] = {grains.world(i), grains.world(j)};
          hint_in[nq] = hints[c1];  // (the forces of initialize_accelerations too: one rule)
          for_lanes += fits_overlap_lanes(query[nq].a.size(), query[nq].b.size());
          if (!ahead)  // (only these chunks grow for them: `more`)
            for_wide += has_wide_hints(query[nq].a.size(), query[nq].b.size()) && (hint_in[nq] & kOverlapHintValid);
          ++nq;
        }
        if (ahead) fetch_second_grains(grains, pairs, velocity, spin, c1, std::min(np, c1 + kOverlapChunk));
        // (The contact line's end points and chord only where the scalar law runs, which may be
        // any law, and for the records: the law's lanes and this loop read none of them.)
        intersect_convex_batch(std::span<const OverlapQuery>(query, nq), overlap, overlapping, &blocks_[b0].lanes,
                               hint_in, hint_out, !in_lanes);
        if (in_lanes) {
          for (std::size_t q = nq; q % law_lanes::kWidth != 0; ++q) {  // (a last pass reads whole rows)
            index[q] = index[0];
            first[q] = first[0];
            second[q] = second[0];
          }
          law_lanes::coulomb_spring(
              {overlap, overlapping, index, first, second, lin, vel, spin_rate, history, material, params, step_dt}, nq,
              lr);
          blocks_[b0].law_passes += (nq + law_lanes::kWidth - 1) / law_lanes::kWidth;
        }
        c0 = c1;
        for (std::size_t q = 0; q < nq; ++q) {
          const std::size_t p = index[q];
          const std::size_t b = p / kBlock;
          if (b != sb) close_sums(b);
          const std::uint32_t i = first[q], j = second[q];
          const Overlap& ov = overlap[q];
          if (on_step) hints[p] = hint_out[q];
          if (!overlapping[q]) {
            // Separation ends the contact: its history dies with it (model.md §2).
            active[p] = 0;
            history[p] = ContactHistory{};
            if (on_step) apart_.found_apart(p, i, j, grains);
            continue;
          }
          if (on_step) apart_.found_overlapping(p);
          // The force on i (-f on j), its torques about the centres, cross(c - x, f) (those
          // add_force forms), the contact's state and energies: from the lanes, or here.
          Vec2 f;
          double ti, tj, en, et, fric;
          bool sliding;
          if (in_lanes) {
            f = {lr.fx[q], lr.fy[q]};
            ti = lr.torque_i[q];
            tj = lr.torque_j[q];
            en = lr.energy_normal[q];
            et = lr.energy_tangential[q];
            fric = lr.friction_loss[q];
            sliding = (lr.sliding[q / law_lanes::kWidth] >> (q % law_lanes::kWidth)) & 1u;
            history[p].dx_t = lr.dx_t[q];
          } else {
            // Eq. (3): relative velocity of the two material points at the overlap centroid;
            // branch vectors point from each centre of mass to that point.
            const Vec2 li = ov.centroid - lin[i][0];
            const Vec2 lj = ov.centroid - lin[j][0];
            const Vec2 vi = vel[i] + cross(spin_rate[i], li);
            const Vec2 vj = vel[j] + cross(spin_rate[j], lj);
            ContactInput in;
            in.overlap = &ov;
            in.rel_velocity = vi - vj;
            in.dt = step_dt;
            ContactResult res;
            law.compute(in, params(material[i], material[j]), history[p], res);
            f = res.force;
            ti = cross(li, f);
            tj = cross(lj, f);
            en = res.energy_normal;
            et = res.energy_tangential;
            fric = res.friction_loss;
            sliding = res.sliding;
            if (recording) records[p] = ContactRecord{i, j, ov, res};
          }
          active[p] = sliding ? PairList::kSliding : PairList::kSticking;
          pair_force[p] = f;
          pair_point[p] = ov.centroid;
          pair_normal[p] = ov.normal;
          // The force on i and j: on one thread on both, on threads on those whose home
          // segment this is (a grain's first pair is at most this one, so at or after
          // `home` means in this segment); the others' are late (accumulate_stage).
          if (one_thread || first_pair[i] >= home) {
            force[i] += f;
            torque[i] += ti;
          }
          if (one_thread || first_pair[j] >= home) {
            force[j] -= f;
            torque[j] -= tj;
          }
          s.en += en;
          s.et += et;
          s.fric += fric;
          if (ov.depth > overlap_frac * std::min(radius[i], radius[j]) && bad_overlap_[b] == std::uint32_t(-1))
            bad_overlap_[b] = static_cast<std::uint32_t>(p);
        }
      }
      close_sums(b1);
    };
    for_blocks(static_cast<std::ptrdiff_t>(ns), parallel(), stealing_, [&](std::ptrdiff_t seg) {
      const std::size_t b0 = static_cast<std::size_t>(seg) * seg_blocks, b1 = std::min(nb, b0 + seg_blocks);
      segment(b0, b1);
    });
  };
  if (const auto* paper_law = dynamic_cast<const CoulombSpringLaw*>(law_.get()))
    sweep(*paper_law);
  else
    sweep(*law_);

  if (record_contacts) {
    std::size_t k = 0;
    for (std::size_t p = 0; p < np; ++p)
      if (pairs.active[p]) records[k++] = records[p];
    records.resize(k);
    record_contacts = false;
  }
  BlockSums total;
  for (const BlockSums& s : blocks_) {
    total.en += s.en;
    total.et += s.et;
    total.fric += s.fric;
    total.left_apart += s.left_apart;
    total.lanes.passes += s.lanes.passes;
    total.law_passes += s.law_passes;
    total.lanes.pairs += s.lanes.pairs;
  }
  profile.pairs_left_apart += total.left_apart;
  profile.lanes.passes += total.lanes.passes;
  profile.law_passes += total.law_passes;
  profile.lanes.pairs += total.lanes.pairs;
  energies.elastic_normal = total.en;
  energies.elastic_tangential = total.et;
  energies.dissipated_friction += total.fric;
  for (std::uint32_t p : bad_overlap_) {
    if (p == std::uint32_t(-1)) continue;
    // The crash files show the forces the step had before its sums, whatever the threads.
    clear_forces();
    const std::uint32_t i = PairList::first(pairs.key(p));
    const std::uint32_t j = PairList::second(pairs.key(p));
    throw SimulationError("runaway overlap: depth exceeds " + std::to_string(frac) +
                              " of the smaller grain radius (time step too large or load too high?)",
                          {i, j}, time + dt, step_count + 1);
  }
}

// A contact's force f at point c added to grain i (-f to grain j): the contacts stage
// on its home grains (to both on one thread, in key order), the accumulate stage for the
// late ones (on threads). The same operations either way.
inline void World::add_force_to(std::uint32_t i, Vec2 f, Vec2 c) {
  add_force(grains.force.data(), grains.torque.data(), grains.lin.data(), i, f, c);
}
inline void World::subtract_force_from(std::uint32_t j, Vec2 f, Vec2 c) {
  subtract_force(grains.force.data(), grains.torque.data(), grains.lin.data(), j, f, c);
}

// The per-grain steps of the passes below, inline: called once per grain in a loop.
inline void World::open_external_books(std::size_t i) {
  // ext_force collects what acts on the packing from outside, for the work books: body
  // force and loads on free grains; on a prescribed grain, the driver, which balances
  // whatever the packing exerts on it. It starts as minus the contact part of a grain that
  // is not fixed (0 on a fixed one); a free grain gets its whole force back when the
  // step's forces are complete (close_external_books), a prescribed one keeps minus the
  // contact part (the driver). Its storage is the rates' (store_rates), free after the
  // contacts stage and already sized for every grain.
  if (grains.motion[i] == Motion::Fixed) {
    step_.vec[i] = Vec2{};
    step_.rot[i] = 0.0;
  } else {
    step_.vec[i] = -grains.force[i];
    step_.rot[i] = -grains.torque[i];
  }
  const Vec2 g = settings_.gravity;
  // (Only when there is gravity: adding +0 would turn a force of -0 into +0.)
  if ((g.x != 0.0 || g.y != 0.0) && grains.motion[i] == Motion::Free) grains.force[i] += g * grains.mass[i];
}

inline void World::close_external_books(std::size_t i) {
  if (grains.motion[i] == Motion::Free) {
    step_.vec[i] += grains.force[i];
    step_.rot[i] += grains.torque[i];
  }
}

inline void World::add_kinetic(std::size_t i, double& translational, double& rotational) const {
  if (grains.motion[i] != Motion::Free) return;
  const double dt = settings_.dt;
  translational += 0.5 * grains.mass[i] * norm2(grains.velocity(i, dt));
  const double w = grains.spin(i, dt);
  rotational += 0.5 * grains.inertia[i] * w * w;
}

void World::accumulate_stage() {
  // Every grain sums its contacts in key order, so the forces are bit-identical for every
  // thread count. The contacts stage has added them all on one thread, and on threads
  // those of each grain's home segment; its late pairs follow here, in key order
  // (ContactSchedule, the force order).
  if (!late_forces_) {
    for (std::size_t i = 0; i < grains.size(); ++i) open_external_books(i);
    return;
  }
  const ContactSchedule& sc = schedule_;
  for_index(static_cast<std::ptrdiff_t>(grains.size()), true, stealing_, [&](std::ptrdiff_t gi) {
    const std::uint32_t i = static_cast<std::uint32_t>(gi);
    for (std::uint32_t q = sc.force_late_start[i]; q < sc.force_late_start[i + 1]; ++q) {
      const std::uint32_t e = sc.force_late[q];
      const std::uint32_t p = e & ~ContactSchedule::kSecond;
      if (!pairs.active[p]) continue;
      if (e & ContactSchedule::kSecond)
        subtract_force_from(i, pairs.force[p], pairs.point[p]);
      else
        add_force_to(i, pairs.force[p], pairs.point[p]);
    }
    open_external_books(i);
  });
}

void World::external_stage() {
  // The contact forces are summed and the body force added (open_external_books); the
  // loads add theirs.
  for (auto& load : loads) load->apply(*this);
}

void World::account_work() {
  // Work of the external forces over the step: force times the displacement of the
  // step (x^{n+1} - x^n), exact for forces constant over the step. The kinetic energies
  // of the new state are summed in the same pass (the same blocks and additions as
  // refresh_energies).
  const Vec2* const ext_force = step_.vec.data();
  const double* const ext_torque = step_.rot.data();
  const auto w = blocked_sums<3>(grains.size(), parallel(), stealing_, [&](std::size_t i, std::array<double, 3>& acc) {
    if (grains.motion[i] == Motion::Fixed) return;
    acc[0] += dot(ext_force[i], grains.lin[i][0] - start_position_[i]) +
              ext_torque[i] * (grains.ang[i][0] - start_angle_[i]);
    add_kinetic(i, acc[1], acc[2]);
  });
  energies.work_external += w[0];
  energies.kinetic_translational = w[1];
  energies.kinetic_rotational = w[2];
}

void World::correct() {
  const double h = 0.5 * settings_.dt * settings_.dt;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(grains.size());
  static_assert(sizeof(Vec2) == 2 * sizeof(double), "a Vec2 array is its components, x and y interleaved");
  // The lowest bad grain, whichever thread finds it: a minimum does not depend on the order.
  std::atomic<std::uint32_t> lowest{std::uint32_t(-1)};
  const std::ptrdiff_t nb = (n + kRotationBlock - 1) / kRotationBlock;
  for_index(nb, parallel(), stealing_, [&](std::ptrdiff_t b) {
    const std::ptrdiff_t i0 = b * kRotationBlock, i1 = std::min(n, i0 + kRotationBlock);
    const std::size_t len = static_cast<std::size_t>(i1 - i0);
    // The block's accelerations f/m and T/I, divided in vector lanes (block_ops.hpp; also
    // for grains that are not free, whose values are not used).
    // (Plain doubles: an array of Vec2 would be zeroed first.)
    double acc[2 * kRotationBlock], turn[kRotationBlock];
    divide_pairs_block(&grains.force[i0].x, &grains.mass[i0], acc, len);
    divide_each_block(&grains.torque[i0], &grains.inertia[i0], turn, len);
    // The block's grains with the step's forces complete: the external books close, then
    // the Gear corrector (model.md §4; in vector lanes, gear_lanes.hpp); a state that is
    // not finite is reported.
    for (std::ptrdiff_t i = i0; i < i1; ++i) close_external_books(static_cast<std::size_t>(i));
    gear::correct_block(&grains.lin[i0], &grains.ang[i0], acc, turn, &grains.motion[i0], len, h);
    for (std::ptrdiff_t i = i0; i < i1; ++i) {
      if (grains.motion[i] != Motion::Free) continue;
      const Vec2 x = grains.lin[i][0];
      if (std::isfinite(x.x) && std::isfinite(x.y) && std::isfinite(grains.ang[i][0]) &&
          std::isfinite(grains.lin[i][1].x) && std::isfinite(grains.lin[i][1].y))
        continue;
      const std::uint32_t bad = static_cast<std::uint32_t>(i);
      for (std::uint32_t cur = lowest.load(std::memory_order_relaxed);
           bad < cur && !lowest.compare_exchange_weak(cur, bad, std::memory_order_relaxed);) {
      }
    }
  });
  const std::uint32_t bad = lowest.load();
  if (bad != std::uint32_t(-1))
    throw SimulationError("non-finite position or velocity (NaN or infinity)", {bad}, time + settings_.dt,
                          step_count + 1);
}

void World::dissipate() {
  double removed = damp_contacts(grains, pairs, table_, settings_.dt, schedule_, parallel());
  for (auto& load : loads) removed += load->dissipate(*this);
  energies.dissipated_damping += removed;
}

std::vector<ContactRecord> World::contact_snapshot() const {
  std::vector<ContactRecord> out;
  const double dt = settings_.dt;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    if (!pairs.active[p]) continue;
    ContactRecord r;
    r.i = PairList::first(pairs.key(p));
    r.j = PairList::second(pairs.key(p));
    std::uint16_t next = 0;  // (the step's rule: from the pair's hint)
    if (!intersect_convex(grains.world(r.i), grains.world(r.j), r.overlap, pairs.hint[p], next)) continue;
    ContactHistory h = pairs.history[p];  // a copy: the world's history stays as it is
    ContactInput in{&r.overlap, Vec2{}, dt};
    law_->compute(in, pair_params(r.i, r.j), h, r.result);
    out.push_back(r);
  }
  return out;
}

void World::refresh_energies() {
  const auto k = blocked_sums<2>(grains.size(), parallel(), stealing_,
                                 [this](std::size_t i, std::array<double, 2>& acc) { add_kinetic(i, acc[0], acc[1]); });
  energies.kinetic_translational = k[0];
  energies.kinetic_rotational = k[1];
}

}  // namespace polydem
