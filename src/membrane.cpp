// Membrane construction: convex hull, then iterative inward refinement under the
// bending-angle rule. See docs/membrane.md for the algorithm and its guarantees.
#include "polydem/membrane.hpp"

#include "polydem/bend_rule.hpp"
#include "polydem/predicates.hpp"

#include "membrane_band.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <unordered_map>
#include <utility>

namespace polydem {
namespace {

using u32 = std::uint32_t;
constexpr u32 kNone = std::numeric_limits<u32>::max();
// The boundary band is tried from this many grains on (below, the interior it leaves
// out is small). Its tries, each a build from its selection, may together select this
// share of the grains, and be at most this many: a deep pore or a grain far out can make
// every try fail, and then they are paid on top of the build from every grain (measured
// up to 2.2 times that build alone: docs/membrane.md, "The boundary band").
constexpr std::size_t kBandMinGrains = 256;
constexpr double kBandMaxShare = 0.7;
constexpr int kBandMaxAttempts = 6;

// Every orientation decision of the builder (hull, segment crossings, inside a grain) is
// exact (orient_sign): with rounded signs, which far-away edges and grains a test met,
// hence the grid's cell sizes, could change the membrane of near-degenerate inputs
// (docs/membrane.md, "Exact predicates").

/// Closed segment intersection (touching counts), for segments without shared endpoints.
bool segments_intersect(Vec2 p1, Vec2 p2, Vec2 q1, Vec2 q2) {
  const int o1 = orient_sign(p1, p2, q1);
  const int o2 = orient_sign(p1, p2, q2);
  const int o3 = orient_sign(q1, q2, p1);
  const int o4 = orient_sign(q1, q2, p2);
  if (o1 == 0 && o2 == 0) {  // collinear: overlap of the projections
    const bool use_x = std::abs(p2.x - p1.x) >= std::abs(p2.y - p1.y);
    auto lo_hi = [use_x](Vec2 a, Vec2 b) {
      const double u = use_x ? a.x : a.y, v = use_x ? b.x : b.y;
      return std::pair{std::min(u, v), std::max(u, v)};
    };
    const auto [a0, a1] = lo_hi(p1, p2);
    const auto [b0, b1] = lo_hi(q1, q2);
    return a0 <= b1 && b0 <= a1;
  }
  return o1 * o2 <= 0 && o3 * o4 <= 0;
}

/// Interiors of two convex cones (opening angle < pi, apex shared) overlap.
/// A cone is given by its two boundary directions, counter-clockwise from u1 to u2.
bool strictly_inside(Vec2 d, Vec2 u1, Vec2 u2) { return cross(u1, d) > 0.0 && cross(d, u2) > 0.0; }
bool same_dir(Vec2 a, Vec2 b) { return cross(a, b) == 0.0 && dot(a, b) > 0.0; }
bool cones_overlap(Vec2 u1, Vec2 u2, Vec2 w1, Vec2 w2) {
  return strictly_inside(w1, u1, u2) || strictly_inside(w2, u1, u2) || strictly_inside(u1, w1, w2) ||
         strictly_inside(u2, w1, w2) || (same_dir(u1, w1) && same_dir(u2, w2));
}

/// A map from keys below a known bound to u32 (kNone when absent): a flat vector over the
/// keys for a build from the boundary band, whose keys are few, and hashed for a build
/// from every grain, whose first build is the peak of a run's memory (docs/performance.md,
/// "Memory"): per vertex or cell of the whole sample it keeps nothing. The builds from the
/// band of the 400-grain step scene take 12 % less time with flat maps.
class KeyMap {
 public:
  void reset(std::size_t keys, bool flat) {
    flat_ = flat;
    hashed_.clear();
    flat_values_.clear();
    if (flat_) flat_values_.assign(keys, kNone);
  }
  u32 get(std::size_t key) const {
    if (flat_) return flat_values_[key];
    const auto it = hashed_.find(key);
    return it == hashed_.end() ? kNone : it->second;
  }
  /// The key's value, to write (kNone where it had none): one lookup.
  u32& at(std::size_t key) { return flat_ ? flat_values_[key] : hashed_.try_emplace(key, kNone).first->second; }

 private:
  bool flat_ = false;
  std::vector<u32> flat_values_;
  std::unordered_map<std::size_t, u32> hashed_;
};

/// Uniform grid over the bounding box of the points; enumerates the cells covering a
/// convex polygon (conservatively, with a small padding).
struct Grid {
  double x0 = 0, y0 = 0, h = 1;
  int nx = 1, ny = 1;

  int cx(double x) const { return std::clamp(static_cast<int>(std::floor((x - x0) / h)), 0, nx - 1); }
  int cy(double y) const { return std::clamp(static_cast<int>(std::floor((y - y0) / h)), 0, ny - 1); }
  std::size_t id(int ix, int iy) const { return static_cast<std::size_t>(iy) * nx + ix; }

  template <class F>
  void cover(const Vec2* poly, int n, F&& visit) const {
    double xmin = poly[0].x, xmax = poly[0].x;
    for (int i = 1; i < n; ++i) { xmin = std::min(xmin, poly[i].x); xmax = std::max(xmax, poly[i].x); }
    const double pad = 1e-7 * h;
    const int ix0 = cx(xmin - pad), ix1 = cx(xmax + pad);
    for (int ix = ix0; ix <= ix1; ++ix) {
      const double sx0 = std::max(xmin, x0 + ix * h) - pad;
      const double sx1 = std::min(xmax, x0 + (ix + 1) * h) + pad;
      double ylo = std::numeric_limits<double>::infinity(), yhi = -ylo;
      for (int i = 0; i < n; ++i) {
        const Vec2 p = poly[i], q = poly[(i + 1) % n];
        const double ex0 = std::min(p.x, q.x), ex1 = std::max(p.x, q.x);
        if (ex1 < sx0 || ex0 > sx1) continue;
        if (q.x == p.x) {
          ylo = std::min({ylo, p.y, q.y}); yhi = std::max({yhi, p.y, q.y});
          continue;
        }
        for (double xs : {std::max(ex0, sx0), std::min(ex1, sx1)}) {
          const double t = std::clamp((xs - p.x) / (q.x - p.x), 0.0, 1.0);
          const double y = p.y + t * (q.y - p.y);
          ylo = std::min(ylo, y); yhi = std::max(yhi, y);
        }
      }
      if (ylo > yhi) continue;
      const int iy0 = cy(ylo - pad), iy1 = cy(yhi + pad);
      for (int iy = iy0; iy <= iy1; ++iy) visit(id(ix, iy));
    }
  }
};

void validate(std::span<const Vec2> wv, std::span<const u32> off, const MembraneOptions& o) {
  if (off.size() < 2 || off.front() != 0 || off.back() != wv.size())
    throw std::invalid_argument("build_membrane: offsets must have n+1 entries from 0 to vertices.size()");
  for (std::size_t g = 0; g + 1 < off.size(); ++g)
    if (off[g + 1] < off[g] + 3) throw std::invalid_argument("build_membrane: a grain has fewer than 3 vertices");
  if (!(o.theta_th >= 0.0 && o.theta_th < M_PI))
    throw std::invalid_argument("build_membrane: theta_th must be in [0, pi)");
  if (!(o.cell_scale >= 0.25 && o.cell_scale <= 16.0))
    throw std::invalid_argument("build_membrane: cell_scale must be in [0.25, 16]");
  for (const Vec2& p : wv)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw std::invalid_argument("build_membrane: non-finite vertex");
}

/// What a build from the boundary band knows of the whole input: the band and its depth,
/// and the numbers of vertices and grains the grids are sized for, those of the whole
/// input, so that its grids are the whole build's, cell for cell (the same bounding box:
/// docs/membrane.md, "The boundary band").
struct BandContext {
  const membrane_band::Band* band;
  double depth;
  std::size_t vertices, grains;
};

class Builder {
 public:
  Builder(std::span<const Vec2> v, std::span<const u32> off, const MembraneOptions& o,
          std::optional<BandContext> band = std::nullopt)
      : wv_(v),
        off_(off),
        theta_(o.theta_th),
        half_tan_(std::tan(0.5 * o.theta_th)),
        bend_rule_(o.theta_th),
        cell_scale_(o.cell_scale),
        band_(band) {}

  /// nullopt when a build from the band looked outside it (its result could then differ
  /// from the whole input's).
  std::optional<Membrane> run() {
    dedupe();
    build_grid();
    hull();
    refine();
    if (!inside_band_) return std::nullopt;
    return output();
  }

  /// After a build from the band that looked outside it: the depth that would have held
  /// the query that did.
  double needed_depth() const { return needed_depth_; }

 private:
  std::span<const Vec2> wv_;
  std::span<const u32> off_;
  double theta_;
  double half_tan_;  // tan(theta / 2): the lens's height per half edge
  BendRule bend_rule_;
  double cell_scale_;
  std::optional<BandContext> band_;
  bool inside_band_ = true;  // every query of a build from the band stayed inside it
  double needed_depth_ = 0.0;
  // The builder indexes every vertex of the sample, and its first build is the peak of a
  // run's memory (docs/performance.md, "Memory"), so per vertex it keeps its place in
  // the sorted order and a cell entry only (4 bytes each): a unique position is named by
  // the sorted index of its first vertex (`head`) and read through it (`pos`), a
  // vertex's grain is found in the offsets (`owner`), the membrane's links and edge
  // lists (proportional to the boundary) are maps (hashed unless the build is from the
  // band: KeyMap), and the query stamps are per cell.
  std::vector<u32> order_;  // global vertex indices sorted by (x, y, index)
  Grid grid_;
  double diag_ = 0.0;  // diagonal of the bounding box of all vertices
  std::vector<u32> cell_start_, cell_pts_;    // CSR: cell -> unique positions (ascending)
  Grid ggrid_;  // for the grains: cells of about 4 grains' area
  std::vector<u32> gcell_start_, gcell_grains_;  // CSR: ggrid_ cell -> grains whose bounding box meets it
  // cell -> membrane edges (start, end) meeting it: a list per cell, newest first,
  // threaded through edge_nodes_ (lazy; stale entries are skipped by the readers)
  struct EdgeNode {
    u32 a, b, next;
  };
  KeyMap edge_head_;  // cell -> newest edge node (kNone: none)
  std::vector<EdgeNode> edge_nodes_;
  // The membrane as a doubly linked list of unique positions; a position is on the
  // membrane iff it has a successor (positions are only ever inserted).
  KeyMap next_, prev_;
  std::vector<u32> cell_stamp_;  // per grid_ cell, for nearest_candidate
  u32 stamp_id_ = 0;
  u32 start_ = kNone;

  /// Position of unique position u: that of its representative (lowest global index).
  Vec2 pos(u32 u) const { return wv_[order_[u]]; }
  /// Sorted index s names a unique position (is the first vertex at its position).
  bool head(std::size_t s) const { return s == 0 || !(wv_[order_[s]] == wv_[order_[s - 1]]); }
  /// Grain owning global vertex gv.
  u32 owner(u32 gv) const {
    return static_cast<u32>(std::upper_bound(off_.begin(), off_.end(), gv) - off_.begin() - 1);
  }

  // Vertices at identical positions (touching grains) are merged; the representative
  // is the lowest global index, so the output is independent of sort stability. Unique
  // positions are named by the sorted index of their representative, which orders them
  // as their rank among the unique positions would (ties "by lowest index" below).
  void dedupe() {
    const std::size_t n = wv_.size();
    // Sorted by (x, y, index), the vertices of one position are consecutive and
    // ascending, the representative first.
    std::vector<u32>& order = order_;
    order.resize(n);
    std::iota(order.begin(), order.end(), u32{0});
    std::sort(order.begin(), order.end(), [this](u32 p, u32 q) {
      const Vec2 a = wv_[p], b = wv_[q];
      if (a.x != b.x) return a.x < b.x;
      if (a.y != b.y) return a.y < b.y;
      return p < q;
    });
  }

  u32 next(u32 a) const { return next_.get(a); }
  u32 prev(u32 a) const { return prev_.get(a); }
  bool on_membrane(u32 a) const { return next_.get(a) != kNone; }
  void link(u32 a, u32 b) {
    next_.at(a) = b;
    prev_.at(b) = a;
  }

  void build_grid() {
    const u32 nv = static_cast<u32>(order_.size());
    double xmin = pos(0).x, xmax = xmin, ymin = pos(0).y, ymax = ymin;
    for (u32 u = 0; u < nv; ++u) {
      const Vec2 p = pos(u);
      xmin = std::min(xmin, p.x); xmax = std::max(xmax, p.x);
      ymin = std::min(ymin, p.y); ymax = std::max(ymax, p.y);
    }
    const double w = xmax - xmin, hgt = ymax - ymin;
    const double ext = std::max(w, hgt);
    diag_ = std::hypot(w, hgt);
    // Sized by the vertices, not the distinct positions, which a build from the band
    // cannot know of the whole input.
    const double n = static_cast<double>(band_ ? band_->vertices : wv_.size());
    double h = std::sqrt(std::max(w * hgt, 1e-6 * ext * ext) / n) * 2.0 * cell_scale_;
    if (!(h > 0.0)) h = 1.0;
    h = std::max(h, ext / 4096.0);
    grid_.h = h;
    grid_.x0 = xmin;
    grid_.y0 = ymin;
    grid_.nx = std::max(1, static_cast<int>(std::floor(w / h)) + 1);
    grid_.ny = std::max(1, static_cast<int>(std::floor(hgt / h)) + 1);
    const std::size_t cells = static_cast<std::size_t>(grid_.nx) * grid_.ny;
    build_csr(cells, cell_start_, cell_pts_, [&](auto&& add) {
      for (u32 u = 0; u < nv; ++u) {
        if (!head(u)) continue;
        const Vec2 p = pos(u);
        add(grid_.id(grid_.cx(p.x), grid_.cy(p.y)), u);
      }
    });
    // Flat where the keys are few: the positions of a build from the band, and the cells
    // of its grid where they are not many more than its vertices (the grid is the whole
    // input's: a large sample's band build has ~7 times more cells than vertices, and
    // fresh pages for them cost more than the lookups they save).
    edge_head_.reset(cells, band_.has_value() && cells <= 2 * order_.size());
    next_.reset(nv, band_.has_value());
    prev_.reset(nv, band_.has_value());
    edge_nodes_.clear();
    cell_stamp_.assign(cells, 0);
    // grains by bounding box, for the "vertex strictly inside another grain" test
    const u32 ng = static_cast<u32>(off_.size() - 1);
    const double ng_cells = static_cast<double>(band_ ? band_->grains : ng);
    double hg = std::max(2.0 * cell_scale_ * std::sqrt(std::max(w * hgt, 1e-6 * ext * ext) / ng_cells), ext / 4096.0);
    if (!(hg > 0.0)) hg = 1.0;  // all vertices at one point (refused later as collinear)
    ggrid_ = {xmin, ymin, hg, std::max(1, static_cast<int>(std::floor(w / hg)) + 1),
              std::max(1, static_cast<int>(std::floor(hgt / hg)) + 1)};
    auto for_grain_cells = [&](u32 g, auto&& f) {
      double gx0 = wv_[off_[g]].x, gx1 = gx0, gy0 = wv_[off_[g]].y, gy1 = gy0;
      for (u32 k = off_[g] + 1; k < off_[g + 1]; ++k) {
        gx0 = std::min(gx0, wv_[k].x); gx1 = std::max(gx1, wv_[k].x);
        gy0 = std::min(gy0, wv_[k].y); gy1 = std::max(gy1, wv_[k].y);
      }
      for (int iy = ggrid_.cy(gy0); iy <= ggrid_.cy(gy1); ++iy)
        for (int ix = ggrid_.cx(gx0); ix <= ggrid_.cx(gx1); ++ix) f(ggrid_.id(ix, iy));
    };
    build_csr(static_cast<std::size_t>(ggrid_.nx) * ggrid_.ny, gcell_start_, gcell_grains_, [&](auto&& add) {
      for (u32 g = 0; g < ng; ++g) for_grain_cells(g, [&](std::size_t c) { add(c, g); });
    });
  }

  // Cell -> items CSR by counting sort, items in the order `each` gives them. `each(add)`
  // calls add(cell, item) for every entry and is run twice (count, then fill), so no
  // per-entry cell index is stored; start[c + 1] serves as the fill pointer of cell c.
  template <class Each>
  static void build_csr(std::size_t cells, std::vector<u32>& start, std::vector<u32>& items, Each&& each) {
    start.assign(cells + 2, 0);
    each([&](std::size_t c, u32) { ++start[c + 2]; });
    for (std::size_t c = 0; c < cells; ++c) start[c + 2] += start[c + 1];
    items.resize(start[cells + 1]);
    each([&](std::size_t c, u32 item) { items[start[c + 1]++] = item; });
    start.pop_back();
  }

  // True when segment (p, q) properly crosses an edge of some grain, i.e. would pass
  // through a grain's interior (touching at end points does not count).
  bool crosses_grain(u32 p, u32 q) {
    const Vec2 pp = pos(p), pq = pos(q);
    const Vec2 seg[2] = {pp, pq};
    const double sx0 = std::min(pp.x, pq.x), sx1 = std::max(pp.x, pq.x);
    const double sy0 = std::min(pp.y, pq.y), sy1 = std::max(pp.y, pq.y);
    bool hit = false;
    // A grain in several of the cells is tested again in each (same verdict).
    ggrid_.cover(seg, 2, [&](std::size_t c) {
      for (u32 i = gcell_start_[c]; i < gcell_start_[c + 1] && !hit; ++i) {
        const u32 g = gcell_grains_[i], b = off_[g], e = off_[g + 1];
        // A grain whose bounding box misses the segment's cannot cross it (exact: min and
        // max are). The box is cheaper to form than the vertices' sides: the builds from
        // the band took 5 % less time with it.
        double gx0 = wv_[b].x, gx1 = gx0, gy0 = wv_[b].y, gy1 = gy0;
        for (u32 k = b + 1; k < e; ++k) {
          gx0 = std::min(gx0, wv_[k].x);
          gx1 = std::max(gx1, wv_[k].x);
          gy0 = std::min(gy0, wv_[k].y);
          gy1 = std::max(gy1, wv_[k].y);
        }
        if (gx1 < sx0 || gx0 > sx1 || gy1 < sy0 || gy0 > sy1) continue;
        // The side of each vertex of g with respect to the segment's line is formed once (a
        // vertex ends two edges): the same predicates as edge by edge, half the calls.
        const int s0 = orient_sign(pp, pq, wv_[b]);
        int sk = s0;
        for (u32 k = b; k < e && !hit; ++k) {
          const u32 k1 = (k + 1 == e) ? b : k + 1;
          const int sn = (k1 == b) ? s0 : orient_sign(pp, pq, wv_[k1]);
          hit = sk * sn < 0 && orient_sign(wv_[k], wv_[k1], pp) * orient_sign(wv_[k], wv_[k1], pq) < 0;
          sk = sn;
        }
      }
    });
    return hit;
  }

  // True when position p lies strictly inside some grain (possible only where grains
  // overlap): such a vertex is not on the outer contour of the union of grains.
  bool covered(u32 p) const {
    const Vec2 q = pos(p);
    const std::size_t c = ggrid_.id(ggrid_.cx(q.x), ggrid_.cy(q.y));
    for (u32 i = gcell_start_[c]; i < gcell_start_[c + 1]; ++i) {
      const u32 g = gcell_grains_[i];
      bool inside = true;
      for (u32 k = off_[g]; k < off_[g + 1] && inside; ++k) {
        const u32 k1 = (k + 1 == off_[g + 1]) ? off_[g] : k + 1;
        inside = orient_sign(wv_[k], wv_[k1], q) > 0;
      }
      if (inside) return true;
    }
    return false;
  }

  // Andrew's monotone chain on the unique positions (already sorted by x, then y);
  // collinear points are dropped here and re-inserted by the refinement (height 0).
  void hull() {
    const std::vector<u32> h = monotone_chain(
        static_cast<u32>(order_.size()), [this](u32 i) { return pos(i); }, [this](u32 i) { return head(i); });
    if (h.size() < 3) throw std::invalid_argument("build_membrane: all vertices are collinear");
    for (std::size_t k = 0; k < h.size(); ++k) {
      const u32 a = h[k], b = h[(k + 1) % h.size()];
      link(a, b);
      add_edge(a, b);
    }
    start_ = h[0];
  }

  void add_edge(u32 a, u32 b) {
    const Vec2 seg[2] = {pos(a), pos(b)};
    grid_.cover(seg, 2, [&](std::size_t c) {
      u32& head = edge_head_.at(c);  // (KeyMap's storage: the push does not move it)
      edge_nodes_.push_back({a, b, head});
      head = static_cast<u32>(edge_nodes_.size() - 1);
    });
  }

  // True when the new edge (p, q) would touch or cross any current membrane edge other
  // than the replaced edge (ra, rb); shared endpoints only count when the edges overlap.
  bool edge_blocked(u32 p, u32 q, u32 ra, u32 rb) {
    const Vec2 seg[2] = {pos(p), pos(q)};
    bool blocked = false;
    grid_.cover(seg, 2, [&](std::size_t c) {
      if (blocked) return;
      // The verdict is order-independent (blocked by any edge), so the list order of a
      // cell does not matter.
      for (u32 e = edge_head_.get(c); e != kNone; e = edge_nodes_[e].next) {
        const u32 u = edge_nodes_[e].a, v = edge_nodes_[e].b;
        // An edge in several cells is tested again in each (same verdict).
        if (next(u) != v) continue;  // stale entry
        if (u == ra && v == rb) continue;
        const bool su = (u == p || u == q), sv = (v == p || v == q);
        if (su && sv) { blocked = true; return; }
        if (su || sv) {
          const u32 shared = su ? u : v, other_e = su ? v : u, other_n = (shared == p) ? q : p;
          const Vec2 s = pos(shared);
          if (same_dir(pos(other_e) - s, pos(other_n) - s)) { blocked = true; return; }
          continue;
        }
        if (segments_intersect(pos(p), pos(q), pos(u), pos(v))) { blocked = true; return; }
      }
    });
    return blocked;
  }

  // True when some grain with a vertex at position `at` has interior overlapping the
  // cone (d1 -> d2, CCW) of the triangle that the refinement would cut away.
  bool grain_cone_hit(u32 at, Vec2 d1, Vec2 d2) const {
    for (u32 k = at; k < order_.size() && (k == at || !head(k)); ++k) {
      const u32 gv = order_[k];
      const u32 g = owner(gv);
      const u32 b = off_[g], e = off_[g + 1];
      const u32 nx = (gv + 1 == e) ? b : gv + 1;
      const u32 pv = (gv == b) ? e - 1 : gv - 1;
      const Vec2 o = wv_[gv];
      if (cones_overlap(d1, d2, wv_[nx] - o, wv_[pv] - o)) return true;
    }
    return false;
  }

  // Nearest admissible candidate for edge (a, b): the unique position c on the inner
  // side (or on the segment) with bending angle at c <= theta, of minimal height above
  // the edge line; ties by lowest index. kNone when none.
  u32 nearest_candidate(u32 a, u32 b) {
    const Vec2 pa = pos(a), pb = pos(b);
    const Vec2 ab = pb - pa;
    const double len = norm(ab);
    const Vec2 nrm = perp(ab) / len;
    // Height of the lens {c : bending angle at c <= theta} over the edge; no vertex lies
    // farther than the grid diagonal, which bounds the band loop for theta near pi.
    const double hmax = std::min(0.5 * len * half_tan_, diag_);
    // For theta > pi/2 the lens (a disk segment larger than a half disk) bulges past
    // a and b along the edge, by R - |ab|/2 with R = |ab| / (2 sin(pi - theta)).
    const double side =
        theta_ > 0.5 * M_PI ? std::min(0.5 * len * (1.0 / std::sin(M_PI - theta_) - 1.0), diag_) : 0.0;
    const Vec2 ext = ab * (side / len);
    const double band = grid_.h;
    u32 best = kNone;
    double best_s = std::numeric_limits<double>::infinity();
    double reached = 0.0;  // the top of the last band searched
    ++stamp_id_;
    for (int k = 0;; ++k) {
      const double lo = k * band;
      if (lo > hmax) break;
      const double hi = std::min((k + 1) * band, hmax);
      reached = hi;
      const Vec2 quad[4] = {pa - ext + nrm * lo, pb + ext + nrm * lo, pb + ext + nrm * hi, pa - ext + nrm * hi};
      grid_.cover(quad, 4, [&](std::size_t c) {
        // Bands overlap cells; a cell's points were all examined on its first visit.
        if (cell_stamp_[c] == stamp_id_) return;
        cell_stamp_[c] = stamp_id_;
        for (u32 i = cell_start_[c]; i < cell_start_[c + 1]; ++i) {
          const u32 p = cell_pts_[i];
          if (p == a || p == b) continue;
          const Vec2 pc = pos(p);
          // Ranked by the rounded height; the side (outer side: not a candidate) exactly.
          const double s = std::max(0.0, cross(ab, pc - pa));
          if (s > best_s || (s == best_s && p > best)) continue;
          if (orient_sign(pa, pb, pc) < 0) continue;
          if (!bend_rule_.admits(s, dot(pc - pa, pb - pc))) continue;
          best = p;
          best_s = s;
        }
      });
      if (best != kNone && best_s / len <= hi) break;
      if (hi >= hmax) break;
    }
    if (band_) certify(pa - ext, pb + ext, nrm, reached);
    return best;
  }

  // The answer of nearest_candidate is the lowest of the admissible positions in the lens
  // up to the height `reached` (those above cannot rank lower), and the tests of the
  // refinement that follow look at positions and grains within the rectangle over
  // [from, to] of that height: c, the new edges and the grains at their corners. When the
  // band holds the rectangle (enlarged by its margin), the band's selection has every
  // position in it and every grain that reaches into it, so the whole input's build
  // takes the same decision. Otherwise the band's build is abandoned.
  void certify(Vec2 from, Vec2 to, Vec2 nrm, double reached) {
    const double m = band_->band->margin;
    const Vec2 along = (to - from) / norm(to - from) * m;
    const Vec2 lo = nrm * -m, hi = nrm * (reached + m);
    const Vec2 corners[4] = {from - along + lo, to + along + lo, to + along + hi, from - along + hi};
    const double needed = band_->band->depth_holding(corners);
    if (needed > band_->depth) {
      inside_band_ = false;
      needed_depth_ = needed;
    }
  }

  bool try_refine(u32 a, u32 b, u32 c) {
    if (on_membrane(c)) return false;
    // A vertex inside an overlapping grain: digging to it would cut that grain, and any
    // deeper vertex would leave it outside; keep the edge.
    if (covered(c)) return false;
    const Vec2 pa = pos(a), pb = pos(b), pc = pos(c);
    const bool cut = orient_sign(pa, pb, pc) > 0;  // c strictly inside: a triangle is cut away
    if (cut) {
      // The removed triangle (a, b, c) must not cut into a grain that has a vertex at a
      // corner of it (interior angles at a: b->c, at b: c->a, at c: a->b, all CCW).
      if (grain_cone_hit(a, pb - pa, pc - pa)) return false;
      if (grain_cone_hit(b, pc - pb, pa - pb)) return false;
      if (grain_cone_hit(c, pa - pc, pb - pc)) return false;
    }
    // The new polygon stays simple; then the bending angles at a and b only become
    // more convex, so the rule holds there; wrap-around past pi is excluded too.
    if (edge_blocked(a, c, a, b) || edge_blocked(c, b, a, b)) return false;
    // A grain may cross the removed triangle as a band, with all its vertices outside
    // it (possible for thin, deep triangles): the new edges must not cross grain edges.
    if (cut && (crosses_grain(a, c) || crosses_grain(c, b))) return false;
    if (folds(a, b, c)) return false;
    link(a, c);
    link(c, b);
    add_edge(a, c);
    add_edge(c, b);
    return true;
  }

  static double turn(Vec2 din, Vec2 dout) { return std::atan2(cross(din, dout), dot(din, dout)); }

  // The insertion turns the membrane further left at a (by alpha_a, the angle from
  // b - a to c - a) and at b (by alpha_b, from b - c to b - a), so the rule
  // beta >= -theta keeps holding there, unless the new turn exceeds pi: folding back
  // (which atan2 would report wrapped to a negative angle, missed when theta is large).
  bool folds(u32 a, u32 b, u32 c) const {
    const Vec2 pa = pos(a), pb = pos(b), pc = pos(c);
    const double beta_a = turn(pa - pos(prev(a)), pb - pa);
    const double beta_b = turn(pb - pa, pos(next(b)) - pb);
    const double alpha_a = turn(pb - pa, pc - pa);
    const double alpha_b = turn(pb - pc, pb - pa);
    return !(beta_a + alpha_a < M_PI) || !(beta_b + alpha_b < M_PI);
  }

  void refine() {
    std::vector<std::pair<u32, u32>> work;
    for (u32 a = start_;;) {
      work.emplace_back(a, next(a));
      a = next(a);
      if (a == start_) break;
    }
    std::reverse(work.begin(), work.end());  // process in CCW order from the start
    while (!work.empty() && inside_band_) {
      const auto [a, b] = work.back();
      work.pop_back();
      if (next(a) != b) continue;
      const u32 c = nearest_candidate(a, b);
      if (c == kNone) continue;
      if (try_refine(a, b, c)) {
        work.emplace_back(c, b);
        work.emplace_back(a, c);
      }
    }
  }

  Membrane output() const {
    Membrane m;
    for (u32 a = start_;;) {
      const u32 gv = order_[a];
      const u32 g = owner(gv);
      m.vertices.push_back({g, gv - off_[g]});
      a = next(a);
      if (a == start_) break;
    }
    return m;
  }
};

}  // namespace

Membrane build_membrane(std::span<const Vec2> world_vertices, std::span<const std::uint32_t> offsets,
                        const MembraneOptions& options, MembraneBuildInfo* info) {
  validate(world_vertices, offsets, options);
  MembraneBuildInfo local;
  MembraneBuildInfo& report = info ? *info : local;
  report = {};
  const std::size_t grains = offsets.size() - 1;
  std::optional<membrane_band::Band> band;
  if (options.boundary_band && grains >= kBandMinGrains) band = membrane_band::Band::around(world_vertices);
  if (band && band->precise_enough()) {
    const membrane_band::GrainSizes size = membrane_band::grain_sizes(world_vertices, offsets);
    // A band one mean grain size deep held every query at the first try on the benchmark
    // packings and the step scenes (docs/membrane.md, "The boundary band"). A deep pore
    // asks for more: the next try is at least as deep as the query that failed needed,
    // and at least twice as deep, until the tries have selected kBandMaxShare of the
    // grains or are used up; then the build is from every grain. (Grains that are all
    // points give no size to start from.)
    double depth = size.mean;
    std::size_t selected = 0;  // by the tries so far
    for (int attempt = 0; attempt < kBandMaxAttempts && depth > 0.0; ++attempt) {
      const membrane_band::Selection sel =
          membrane_band::select(*band, world_vertices, offsets, depth + band->margin, size.max);
      selected += sel.grains.size();
      if (static_cast<double>(selected) > kBandMaxShare * static_cast<double>(grains)) break;
      ++report.band_attempts;
      Builder b(sel.vertices, sel.offsets, options, BandContext{&*band, depth, world_vertices.size(), grains});
      if (std::optional<Membrane> m = b.run()) {
        for (MembraneVertex& v : m->vertices) v.grain = sel.grains[v.grain];
        report.grains_built = sel.grains.size();
        return std::move(*m);
      }
      depth = std::max(2.0 * depth, b.needed_depth());
    }
  }
  report.grains_built = grains;
  return *Builder(world_vertices, offsets, options).run();
}

void membrane_positions(const Membrane& membrane, std::span<const Vec2> world_vertices,
                        std::span<const std::uint32_t> offsets, std::vector<Vec2>& out) {
  out.clear();
  for (const MembraneVertex& v : membrane.vertices) out.push_back(world_vertices[offsets[v.grain] + v.vertex]);
}

std::vector<Vec2> membrane_positions(const Membrane& membrane, std::span<const Vec2> world_vertices,
                                     std::span<const std::uint32_t> offsets) {
  std::vector<Vec2> out;
  out.reserve(membrane.vertices.size());
  membrane_positions(membrane, world_vertices, offsets, out);
  return out;
}

double membrane_area(std::span<const Vec2> p) {
  if (p.size() < 3) return 0.0;
  const Vec2 o = p[0];
  double s = 0.0;
  for (std::size_t k = 1; k + 1 < p.size(); ++k) s += cross(p[k] - o, p[k + 1] - o);
  return 0.5 * s;
}

double membrane_area(const Membrane& membrane, std::span<const Vec2> world_vertices,
                     std::span<const std::uint32_t> offsets) {
  const std::vector<Vec2> p = membrane_positions(membrane, world_vertices, offsets);
  return membrane_area(p);
}

double bending_angle(std::span<const Vec2> p, std::size_t k) {
  const std::size_t n = p.size();
  const Vec2 din = p[k] - p[(k + n - 1) % n];
  const Vec2 dout = p[(k + 1) % n] - p[k];
  return std::atan2(cross(din, dout), dot(din, dout));
}

}  // namespace polydem
