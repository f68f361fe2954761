#pragma once
// The Verlet list of candidate pairs, which also carries the contact history.
//
// Every pair whose skin-inflated bounding boxes overlap is a candidate; a contact can
// only exist between candidates until the next rebuild (the skin guarantees it), so the
// history of a contact lives in its candidate slot. When the list is rebuilt, history
// moves to the new list by key (min id << 32 | max id); both lists are sorted by key, so
// iteration order, and therefore every sum over contacts, is independent of hashing,
// threads and rebuild times (practices.md, "Contact history keyed by stable ids").
#include <cstdint>
#include <vector>

#include "polydem/contact_law.hpp"
#include "polydem/vec2.hpp"

namespace polydem {

inline constexpr std::uint64_t pair_key(std::uint32_t a, std::uint32_t b) {
  return a < b ? (std::uint64_t(a) << 32 | b) : (std::uint64_t(b) << 32 | a);
}

class PairList {
 public:
  /// The candidates' keys, sorted ascending; i = key >> 32 < j = key & 0xffffffff. Only
  /// replace() and restore() change them, and each gives the list a new revision(): the
  /// orders derived from the keys (ContactSchedule) are rebuilt when it changes, without
  /// keeping a copy of the keys to compare against (docs/performance.md, "Memory").
  const std::vector<std::uint64_t>& keys() const { return key_; }
  std::uint64_t key(std::size_t p) const { return key_[p]; }
  /// Names the current key list: equal revisions of two lists mean equal keys (a copy
  /// keeps its original's revision; every change draws a new, process-wide unique one;
  /// a replace() with the same keys keeps it).
  std::uint64_t revision() const { return revision_; }

  std::vector<ContactHistory> history;
  /// 0: not touching; kSticking or kSliding: in contact in the last step (sliding when
  /// the Coulomb limit was reached).
  std::vector<std::uint8_t> active;
  static constexpr std::uint8_t kSticking = 1, kSliding = 2;
  /// The overlap kernel's note of the two crossings of the pair's last step (0: none; see
  /// intersect_convex_batch). Part of the state: the next step's overlap depends on it.
  std::vector<std::uint16_t> hint;
  // Per-step results used to accumulate forces on the grains.
  std::vector<Vec2> force;  ///< force on i (j receives -force)
  std::vector<Vec2> point;  ///< point of application (overlap centroid)
  std::vector<Vec2> normal;  ///< contact normal (from j to i), for the damping stage

  std::size_t size() const { return key_.size(); }
  static std::uint32_t first(std::uint64_t k) { return static_cast<std::uint32_t>(k >> 32); }
  static std::uint32_t second(std::uint64_t k) { return static_cast<std::uint32_t>(k & 0xffffffffu); }

  /// Replaces the candidates by `new_keys` (sorted), carrying each surviving contact's
  /// history, active flag and hint over by key. Pairs that drop out were not in contact.
  void replace(std::vector<std::uint64_t> new_keys);
  /// Sets the whole list (a checkpoint being loaded): keys strictly ascending with i < j,
  /// one history and one active flag per key (else std::invalid_argument, and the list
  /// is unchanged); the per-step results start at zero. The caller checks j < grains.
  void restore(std::vector<std::uint64_t> keys, std::vector<ContactHistory> history, std::vector<std::uint8_t> active);
  std::size_t active_count() const;

 private:
  std::vector<std::uint64_t> key_;
  std::uint64_t revision_ = 0;  ///< 0: the empty list of a default-constructed PairList
};

}  // namespace polydem
