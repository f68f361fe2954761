#include "polydem/pair_list.hpp"

#include <algorithm>
#include <numeric>

namespace polydem {

void PairList::replace(std::vector<std::uint64_t> new_keys) {
  std::vector<ContactHistory> new_history(new_keys.size());
  std::vector<std::uint8_t> new_active(new_keys.size(), 0);
  // Two-pointer merge of two sorted key lists.
  std::size_t a = 0;
  for (std::size_t b = 0; b < new_keys.size() && a < key.size(); ++b) {
    while (a < key.size() && key[a] < new_keys[b]) ++a;
    if (a < key.size() && key[a] == new_keys[b]) {
      new_history[b] = history[a];
      new_active[b] = active[a];
    }
  }
  new_keys.shrink_to_fit();  // built by push_back: up to 2x spare capacity otherwise
  key = std::move(new_keys);
  history = std::move(new_history);
  active = std::move(new_active);
  force.assign(key.size(), Vec2{});
  point.assign(key.size(), Vec2{});
  normal.assign(key.size(), Vec2{});
}

std::size_t PairList::active_count() const {
  return static_cast<std::size_t>(active.size() - std::count(active.begin(), active.end(), std::uint8_t{0}));
}

}  // namespace polydem
