#include "polydem/pair_list.hpp"

#include <algorithm>
#include <atomic>
#include <limits>
#include <stdexcept>

namespace polydem {
namespace {

/// Resizes v to n, reallocating with 1/32 headroom when n exceeds the capacity: the
/// candidate count of a packing drifts by a few pairs between rebuilds, so most rebuilds
/// then need no new array (whose copy beside the old one would be a transient of the
/// rebuild), at ~3 % of held memory.
template <class T>
void resize_with_headroom(std::vector<T>& v, std::size_t n) {
  if (n > v.capacity()) v.reserve(n + n / 32);
  v.resize(n);
}

/// Revisions are unique in the process, not only per list: a schedule handed a
/// different list can then never mistake it for the one it was built for. Their values
/// never reach a result (they only decide whether an order is recomputed, and the order
/// is a function of the keys), so the counter's order across threads does not matter.
std::uint64_t next_revision() {
  static std::atomic<std::uint64_t> counter{0};
  return counter.fetch_add(1, std::memory_order_relaxed) + 1;
}

}  // namespace

void PairList::replace(std::vector<std::uint64_t> new_keys) {
  constexpr std::uint32_t kNew = std::numeric_limits<std::uint32_t>::max();
  const std::size_t n_old = key_.size(), n = new_keys.size();
  // src[b]: the old slot of new key b (two-pointer merge of two sorted key lists), or
  // kNew for a new candidate, which starts with zero history.
  std::vector<std::uint32_t> src(n, kNew);
  for (std::size_t a = 0, b = 0; b < n && a < n_old; ++b) {
    while (a < n_old && key_[a] < new_keys[b]) ++a;
    if (a < n_old && key_[a] == new_keys[b]) src[b] = static_cast<std::uint32_t>(a);
  }
  // The history moves within its own arrays: a second history array beside the old one
  // was the peak of a Verlet rebuild (docs/performance.md, "Memory"). Over the matched
  // keys src is strictly increasing. Entries with src[b] >= b are moved first, left to
  // right, then those with src[b] < b, right to left. No entry reads a slot c = src[b]
  // that was already rewritten:
  // - first pass: c was rewritten before b only if c < b, but c = src[b] >= b;
  // - second pass, c rewritten earlier in it: needs c > b, but c = src[b] < b;
  // - second pass, c rewritten by the first pass: then src[c] >= c, but c < b and src
  //   increasing give src[c] < src[b] = c.
  // Unmatched slots are zeroed last.
  const std::size_t n_max = std::max(n, n_old);
  resize_with_headroom(history, n_max);
  resize_with_headroom(active, n_max);
  resize_with_headroom(hint, n_max);
  for (std::size_t b = 0; b < n; ++b)
    if (src[b] != kNew && src[b] >= b) {
      history[b] = history[src[b]];
      active[b] = active[src[b]];
      hint[b] = hint[src[b]];
    }
  for (std::size_t b = n; b-- > 0;)
    if (src[b] != kNew && src[b] < b) {
      history[b] = history[src[b]];
      active[b] = active[src[b]];
      hint[b] = hint[src[b]];
    }
  for (std::size_t b = 0; b < n; ++b)
    if (src[b] == kNew) {
      history[b] = ContactHistory{};
      active[b] = 0;
      hint[b] = 0;
    }
  history.resize(n);
  active.resize(n);
  hint.resize(n);
  // Unchanged keys (a Verlet rebuild that found the same candidates) keep the revision,
  // so the orders derived from them are not recomputed.
  const bool same = new_keys == key_;
  resize_with_headroom(key_, n);
  std::copy(new_keys.begin(), new_keys.end(), key_.begin());
  if (!same) revision_ = next_revision();
  for (std::vector<Vec2>* v : {&force, &point, &normal}) {
    resize_with_headroom(*v, n);
    std::fill(v->begin(), v->end(), Vec2{});
  }
}

void PairList::restore(std::vector<std::uint64_t> keys, std::vector<ContactHistory> hist,
                       std::vector<std::uint8_t> act) {
  if (hist.size() != keys.size() || act.size() != keys.size())
    throw std::invalid_argument("PairList::restore: one history and one active flag per key");
  for (std::size_t k = 0; k < keys.size(); ++k) {
    if (!(first(keys[k]) < second(keys[k]))) throw std::invalid_argument("PairList::restore: a key without i < j");
    if (k > 0 && !(keys[k - 1] < keys[k])) throw std::invalid_argument("PairList::restore: keys not strictly ascending");
  }
  key_ = std::move(keys);
  history = std::move(hist);
  active = std::move(act);
  hint.assign(key_.size(), 0);
  revision_ = next_revision();
  for (std::vector<Vec2>* v : {&force, &point, &normal}) v->assign(key_.size(), Vec2{});
}

std::size_t PairList::active_count() const {
  return static_cast<std::size_t>(active.size() - std::count(active.begin(), active.end(), std::uint8_t{0}));
}

}  // namespace polydem
