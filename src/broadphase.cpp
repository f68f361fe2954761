#include "polydem/broadphase.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace polydem {

namespace {

struct Box {
  double x0, y0, x1, y1;
};

bool overlaps(const Box& a, const Box& b) { return a.x0 <= b.x1 && b.x0 <= a.x1 && a.y0 <= b.y1 && b.y0 <= a.y1; }

bool both_immobile(const Grains& g, std::size_t i, std::size_t j) {
  return g.motion[i] != Motion::Free && g.motion[j] != Motion::Free;
}

}  // namespace

std::vector<std::uint64_t> find_candidate_pairs(const Grains& g, double skin, bool parallel) {
  (void)parallel;  // without OpenMP the serial path is the only one
  const std::size_t n = g.size();
  std::vector<Box> box(n);
  const double h = 0.5 * skin;
#pragma omp parallel for schedule(static) if (parallel)
  for (std::size_t i = 0; i < n; ++i) {
    Box b{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
          std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest()};
    for (const Vec2& v : g.world(i)) {
      b.x0 = std::min(b.x0, v.x);
      b.y0 = std::min(b.y0, v.y);
      b.x1 = std::max(b.x1, v.x);
      b.y1 = std::max(b.y1, v.y);
    }
    box[i] = {b.x0 - h, b.y0 - h, b.x1 + h, b.y1 + h};
  }
  std::vector<std::uint64_t> keys;
  if (n < 2) return keys;

  // Grid cell = the largest box extent among "ordinary" grains (radius <= 4 x median);
  // larger grains go to a separate list checked against everyone.
  // (Scratch arrays are scoped to free them before the next ones: a rebuild's scratch
  // is the peak of a large run's memory, docs/performance.md "Memory".)
  const double r_big = [&] {
    std::vector<double> r(g.radius.begin(), g.radius.end());
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    return 4.0 * r[r.size() / 2];
  }();
  double cell = 0.0;
  double gx0 = std::numeric_limits<double>::max(), gy0 = gx0;
  double gx1 = std::numeric_limits<double>::lowest(), gy1 = gx1;
  std::vector<std::uint32_t> large, small;
  for (std::size_t i = 0; i < n; ++i) {
    if (g.radius[i] > r_big) {
      large.push_back(static_cast<std::uint32_t>(i));
      continue;
    }
    small.push_back(static_cast<std::uint32_t>(i));
    cell = std::max({cell, box[i].x1 - box[i].x0, box[i].y1 - box[i].y0});
    gx0 = std::min(gx0, box[i].x0);
    gy0 = std::min(gy0, box[i].y0);
    gx1 = std::max(gx1, box[i].x1);
    gy1 = std::max(gy1, box[i].y1);
  }

  if (!small.empty()) {
    // Grains spread over a large empty region would make a huge grid: coarsen the cells
    // until there are at most ~4 per grain.
    long nx = 1, ny = 1;
    for (;;) {
      nx = std::max(1L, static_cast<long>((gx1 - gx0) / cell) + 1);
      ny = std::max(1L, static_cast<long>((gy1 - gy0) / cell) + 1);
      if (static_cast<double>(nx) * static_cast<double>(ny) <= 4.0 * static_cast<double>(n) + 16.0) break;
      cell *= 2.0;
    }
    // Counting sort of grains into cells by the lower-left corner of their box: with the
    // cell at least as large as every box, overlapping boxes lie in adjacent cells.
    std::vector<std::uint32_t> start(static_cast<std::size_t>(nx * ny + 1), 0);
    std::vector<std::uint32_t> cell_of(n, 0);
    for (std::uint32_t i : small) {
      const long cx = std::min(nx - 1, static_cast<long>((box[i].x0 - gx0) / cell));
      const long cy = std::min(ny - 1, static_cast<long>((box[i].y0 - gy0) / cell));
      cell_of[i] = static_cast<std::uint32_t>(cy * nx + cx);
      ++start[cell_of[i] + 1];
    }
    for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
    std::vector<std::uint32_t> items(small.size());
    {
      std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
      for (std::uint32_t i : small) items[fill[cell_of[i]]++] = i;
    }

    // The pairs (i, j > i) of the grains small[a, b), in key order: small is ascending,
    // so sorting each grain's few pairs orders the whole run.
    const auto pairs_of = [&](std::size_t a, std::size_t b, std::vector<std::uint64_t>& out) {
      for (std::size_t s = a; s < b; ++s) {
        const std::uint32_t i = small[s];
        const std::size_t first = out.size();
        const long cx = cell_of[i] % nx;
        const long cy = cell_of[i] / nx;
        for (long dy = -1; dy <= 1; ++dy) {
          const long y = cy + dy;
          if (y < 0 || y >= ny) continue;
          for (long dx = -1; dx <= 1; ++dx) {
            const long x = cx + dx;
            if (x < 0 || x >= nx) continue;
            const std::size_t c = static_cast<std::size_t>(y * nx + x);
            for (std::uint32_t k = start[c]; k < start[c + 1]; ++k) {
              const std::uint32_t j = items[k];
              if (j <= i || both_immobile(g, i, j) || !overlaps(box[i], box[j])) continue;
              out.push_back(pair_key(i, j));
            }
          }
        }
        std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
      }
    };
    int threads = 1;
#ifdef _OPENMP
    if (parallel) threads = omp_get_max_threads();
#endif
    keys.reserve(4 * small.size());
    if (threads <= 1) {
      pairs_of(0, small.size(), keys);
    } else {
      // Contiguous slices of `small`, one per thread, concatenated in slice order: the
      // same list as the serial loop, whatever the number of threads. The first slice's
      // pairs are written straight into the list, reserved above for all of them (the
      // reserve is address space: a large block is mapped, and only the pages written
      // are resident), so only the other slices are copied.
      // Copying all of them into a third array was the peak of a two-thread run (~28
      // B/grain at 40,000 grains; docs/performance.md, "Page faults of the rebuilds").
      std::vector<std::vector<std::uint64_t>> part(static_cast<std::size_t>(threads));
#pragma omp parallel for schedule(static, 1) num_threads(threads)
      for (int t = 0; t < threads; ++t) {
        const std::size_t a = small.size() * static_cast<std::size_t>(t) / static_cast<std::size_t>(threads);
        const std::size_t b = small.size() * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(threads);
        std::vector<std::uint64_t>& out = t == 0 ? keys : part[static_cast<std::size_t>(t)];
        if (t > 0) out.reserve(4 * (b - a));
        pairs_of(a, b, out);
      }
      for (std::size_t t = 1; t < part.size(); ++t) {
        keys.insert(keys.end(), part[t].begin(), part[t].end());
        std::vector<std::uint64_t>().swap(part[t]);  // freed at once
      }
    }
  }
  for (std::uint32_t L : large)
    for (std::uint32_t j = 0; j < n; ++j) {
      if (j == L || both_immobile(g, L, j) || !overlaps(box[L], box[j])) continue;
      // A pair of two large grains is found from both sides: keep it once.
      if (g.radius[j] > r_big && j < L) continue;
      keys.push_back(pair_key(L, j));
    }
  if (!large.empty()) {  // their pairs were appended out of order
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  }
  return keys;
}

bool Broadphase::needs_rebuild(const Grains& g) const {
  if (!has_list(g)) return true;
  for (std::size_t i = 0; i < g.size(); ++i)
    if (moved_too_far(g, i)) return true;
  return false;
}

void Broadphase::rebuild(const Grains& g, PairList& pairs, bool parallel) {
  if (skin <= 0.0 && g.size() > 0) {
    std::vector<double> r(g.radius.begin(), g.radius.end());
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    skin = 0.1 * r[r.size() / 2];
  }
  pairs.replace(find_candidate_pairs(g, skin, parallel));
  ref_position.resize(g.size());
  ref_angle.resize(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    ref_position[i] = g.position(i);
    ref_angle[i] = g.angle(i);
  }
  ++rebuilds_;
}

}  // namespace polydem
