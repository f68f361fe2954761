// PairList::replace moves the contact history within its own arrays (src/pair_list.cpp).
// Checked against the plain definition: every new key gets the history and active flag
// of the same key in the old list, or zero if it is new; force, point and normal are
// zero. Random sorted key lists cover growth, shrinkage, keys moving both ways in one
// rebuild, empty lists and identical lists.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <stdexcept>
#include <vector>

#include "polydem/pair_list.hpp"

namespace polydem {
namespace {

std::vector<std::uint64_t> random_keys(std::mt19937_64& rng, std::size_t n, std::uint64_t range) {
  std::vector<std::uint64_t> k(n);
  for (auto& x : k) x = rng() % range;
  std::sort(k.begin(), k.end());
  k.erase(std::unique(k.begin(), k.end()), k.end());
  return k;
}

void check_replace(const PairList& before, const std::vector<std::uint64_t>& new_keys) {
  std::map<std::uint64_t, std::size_t> old_slot;
  for (std::size_t a = 0; a < before.size(); ++a) old_slot[before.key(a)] = a;
  PairList p = before;
  p.replace(new_keys);
  ASSERT_EQ(p.keys(), new_keys);
  ASSERT_EQ(p.history.size(), new_keys.size());
  ASSERT_EQ(p.active.size(), new_keys.size());
  ASSERT_EQ(p.force.size(), new_keys.size());
  for (std::size_t b = 0; b < new_keys.size(); ++b) {
    const auto it = old_slot.find(new_keys[b]);
    const ContactHistory want = it == old_slot.end() ? ContactHistory{} : before.history[it->second];
    const std::uint8_t want_active = it == old_slot.end() ? 0 : before.active[it->second];
    EXPECT_EQ(p.history[b].dx_t, want.dx_t) << "slot " << b;
    EXPECT_EQ(p.history[b].fn_visc, want.fn_visc) << "slot " << b;
    EXPECT_EQ(p.history[b].ft_visc, want.ft_visc) << "slot " << b;
    EXPECT_EQ(p.active[b], want_active) << "slot " << b;
    EXPECT_EQ(p.force[b], Vec2{});
    EXPECT_EQ(p.point[b], Vec2{});
    EXPECT_EQ(p.normal[b], Vec2{});
  }
}

PairList filled(std::mt19937_64& rng, std::vector<std::uint64_t> keys) {
  PairList p;
  p.replace(keys);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t a = 0; a < p.size(); ++a) {
    p.history[a] = {u(rng), u(rng), u(rng)};  // distinct values: a wrong slot shows
    p.active[a] = static_cast<std::uint8_t>(rng() % 3);
    p.force[a] = p.point[a] = p.normal[a] = Vec2{u(rng), u(rng)};
  }
  return p;
}

TEST(PairList, ReplaceCarriesHistoryByKeyInPlace) {
  std::mt19937_64 rng(2026);
  for (int trial = 0; trial < 400; ++trial) {
    const std::uint64_t range = 8 + rng() % 400;
    const PairList before = filled(rng, random_keys(rng, rng() % 200, range));
    check_replace(before, random_keys(rng, rng() % 200, range));  // any mix
    // A Verlet rebuild: most keys kept, a few dropped and a few added.
    std::vector<std::uint64_t> drift;
    for (std::uint64_t k : before.keys())
      if (rng() % 10 != 0) drift.push_back(k);
    for (std::uint64_t k : random_keys(rng, 1 + rng() % 20, range)) drift.push_back(k);
    std::sort(drift.begin(), drift.end());
    drift.erase(std::unique(drift.begin(), drift.end()), drift.end());
    check_replace(before, drift);
  }
  std::mt19937_64 r2(7);
  const PairList some = filled(r2, random_keys(r2, 50, 100));
  check_replace(some, some.keys());  // unchanged
  check_replace(some, {});        // all dropped
  check_replace(PairList{}, some.keys());  // all new
}

// A revision names a key list: a copy keeps it, every change draws a new one that no
// other list has (ContactSchedule relies on this instead of a copy of the keys).
TEST(PairList, EveryChangeOfTheKeysGivesANewRevision) {
  std::mt19937_64 rng(11);
  const std::vector<std::uint64_t> keys = random_keys(rng, 40, 1000);
  PairList a, b;
  EXPECT_EQ(a.revision(), b.revision());  // both empty
  a.replace(keys);
  b.replace(keys);
  EXPECT_NE(a.revision(), b.revision());
  const PairList c = a;
  EXPECT_EQ(c.revision(), a.revision());
  const std::uint64_t before = a.revision();
  a.replace(keys);  // same keys: same revision, nothing to recompute
  EXPECT_EQ(a.revision(), before);
  std::vector<std::uint64_t> more = keys;
  more.push_back(keys.back() + 1);
  a.replace(more);
  EXPECT_NE(a.revision(), before);
  EXPECT_NE(a.revision(), b.revision());
  a.replace(keys);  // back to the old keys: a new revision all the same (a list keeps no history)
  EXPECT_NE(a.revision(), before);
  b.restore(keys, std::vector<ContactHistory>(keys.size()), std::vector<std::uint8_t>(keys.size(), 1));
  EXPECT_NE(b.revision(), a.revision());
  EXPECT_EQ(b.keys(), keys);
  EXPECT_EQ(b.active_count(), keys.size());
  EXPECT_EQ(b.force.size(), keys.size());
}

TEST(PairList, RestoreRejectsMismatchedArrays) {
  PairList p;
  EXPECT_THROW(p.restore({1, 2}, std::vector<ContactHistory>(1), std::vector<std::uint8_t>(2, 0)), std::invalid_argument);
  EXPECT_THROW(p.restore({1, 2}, std::vector<ContactHistory>(2), std::vector<std::uint8_t>(3, 0)), std::invalid_argument);
  const std::uint64_t k01 = pair_key(0, 1), k02 = pair_key(0, 2);
  EXPECT_THROW(p.restore({k02, k01}, std::vector<ContactHistory>(2), std::vector<std::uint8_t>(2, 0)),
               std::invalid_argument);  // not ascending
  EXPECT_THROW(p.restore({k01, k01}, std::vector<ContactHistory>(2), std::vector<std::uint8_t>(2, 0)),
               std::invalid_argument);  // duplicate
  EXPECT_THROW(p.restore({std::uint64_t(3) << 32 | 1}, std::vector<ContactHistory>(1), std::vector<std::uint8_t>(1, 0)),
               std::invalid_argument);  // i > j
  EXPECT_EQ(p.size(), 0u);
}

}  // namespace
}  // namespace polydem
