// The contact law under prescribed motion (Eqs. 1, 2, 5), against closed forms.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include "polydem/contact_law.hpp"
#include "polydem/law_lanes.hpp"
#include "polydem/material.hpp"
#include "polydem/overlap.hpp"
#include "test_support.hpp"

using namespace polydem;

namespace {

struct Fixture {
  ContactParams p;
  Overlap ov;
  CoulombSpringLaw law;
  ContactHistory h;
  Fixture() {
    p.kn = 1e8;
    p.kt = 0.33e8;
    p.mu = 0.25;
    p.gamma_n = 0.0;
    p.gamma_t = 0.0;
    ov.area = 1e-9;
    ov.length = 1e-3;
    ov.depth = 1e-6;
    ov.normal = {0.6, 0.8};
  }
  ContactResult apply(Vec2 vrel, double dt) {
    ContactInput in{&ov, vrel, dt};
    ContactResult r;
    law.compute(in, p, h, r);
    return r;
  }
};

}  // namespace

TEST(ContactLaw, NormalForceIsStiffnessTimesOverlapLength) {
  Fixture f;
  for (double d : {1e-8, 1e-7, 5e-7, 2e-6}) {
    f.ov.depth = d;
    const ContactResult r = f.apply({}, 1e-7);
    EXPECT_DOUBLE_EQ(r.fn, f.p.kn * d);  // Eq. (1)
    EXPECT_NEAR(r.force.x, f.p.kn * d * 0.6, 1e-12 * f.p.kn * d);
    EXPECT_NEAR(r.force.y, f.p.kn * d * 0.8, 1e-12 * f.p.kn * d);
    EXPECT_DOUBLE_EQ(r.energy_normal, 0.5 * f.p.kn * d * d);
  }
}

TEST(ContactLaw, TangentialLoadingSlipsExactlyAtCoulombLimit) {
  Fixture f;
  const Vec2 t = perp(f.ov.normal);
  const double vt = 1e-3, dt = 1e-6;  // 1 nm per step
  const double fn = f.p.kn * f.ov.depth;
  const double limit = f.p.mu * fn;
  // Steps to reach the cap: mu fn / (kt vt dt).
  const int stick_steps = static_cast<int>(std::floor(limit / (f.p.kt * vt * dt)));
  for (int s = 1; s <= stick_steps; ++s) {
    const ContactResult r = f.apply(t * vt, dt);
    ASSERT_FALSE(r.sliding) << "step " << s;
    EXPECT_NEAR(r.ft, -f.p.kt * vt * dt * s, 1e-9 * limit);  // Eq. (2): linear while sticking
    EXPECT_EQ(r.friction_loss, 0.0);
  }
  for (int s = 0; s < 20; ++s) {
    const ContactResult r = f.apply(t * vt, dt);
    EXPECT_TRUE(r.sliding);
    EXPECT_DOUBLE_EQ(std::fabs(r.ft), limit);  // capped exactly at mu f_n
    EXPECT_LT(r.ft, 0.0);                      // opposes the sliding of i along +t
    if (s > 0) {
      EXPECT_NEAR(r.friction_loss, limit * vt * dt, 1e-9 * limit * vt * dt);
    }
  }
}

TEST(ContactLaw, UnloadingFromSlipIsElasticWithTangentialStiffness) {
  Fixture f;
  const Vec2 t = perp(f.ov.normal);
  const double dt = 1e-6, vt = 1e-3;
  for (int s = 0; s < 2000; ++s) f.apply(t * vt, dt);  // well into sliding
  const double limit = f.p.mu * f.p.kn * f.ov.depth;
  double prev = f.apply(t * vt, dt).ft;
  EXPECT_DOUBLE_EQ(prev, -limit);
  for (int s = 0; s < 10; ++s) {
    const ContactResult r = f.apply(t * (-vt), dt);
    EXPECT_FALSE(r.sliding);
    EXPECT_NEAR(r.ft - prev, f.p.kt * vt * dt, 1e-9 * limit);  // slope k_t on reversal
    prev = r.ft;
  }
}

TEST(ContactLaw, NormalUnloadShrinksTheCoulombCap) {
  Fixture f;
  const Vec2 t = perp(f.ov.normal);
  for (int s = 0; s < 500; ++s) f.apply(t * 1e-3, 1e-6);
  f.ov.depth *= 0.5;  // the normal force halves: |f_t| must follow the new cap at once
  const ContactResult r = f.apply({}, 1e-6);
  EXPECT_TRUE(r.sliding);
  EXPECT_DOUBLE_EQ(std::fabs(r.ft), f.p.mu * f.p.kn * f.ov.depth);
}

TEST(ContactLaw, CoulombCapIncludesTheViscousNormalForce) {
  // The cap is mu times the transmitted normal force, elastic plus the damping stage's
  // viscous force of the previous step (clipped at zero).
  Fixture f;
  const Vec2 t = perp(f.ov.normal);
  const double fn = f.p.kn * f.ov.depth;
  for (double visc : {0.3 * fn, -0.4 * fn, -2.0 * fn}) {
    f.h = ContactHistory{};
    f.h.fn_visc = visc;
    ContactResult r;
    for (int s = 0; s < 3000; ++s) r = f.apply(t * 1e-3, 1e-6);
    EXPECT_TRUE(r.sliding);
    EXPECT_DOUBLE_EQ(std::fabs(r.ft), f.p.mu * std::max(0.0, fn + visc));
    EXPECT_EQ(r.fn_visc, visc);
  }
}

TEST(ContactLaw, RotatedLoadedPairKeepsItsForce) {
  // Objectivity (practices.md, MercuryDPM ContactLawTestHelpers): load a pair of
  // overlapping squares tangentially, then rotate the whole configuration rigidly. The
  // geometry rotates, dx_t is a scalar in the contact frame, so |f| is unchanged and the
  // force vector rotates with the pair.
  const ContactParams p = test::elastic_material(1e8, 0.5).contact;
  CoulombSpringLaw law;
  ContactHistory h;
  const auto a0 = test::box({0.0, 0.0}, 1e-3, 1e-3);
  const auto b0 = test::box({0.0, -0.99e-3}, 1.2e-3, 1e-3);
  Overlap ov;
  ASSERT_TRUE(intersect_convex(a0, b0, ov));
  ContactResult r0;
  for (int s = 0; s < 50; ++s) {
    ContactInput in{&ov, perp(ov.normal) * 1e-3, 1e-6};
    law.compute(in, p, h, r0);
  }
  ASSERT_FALSE(r0.sliding);
  ASSERT_NE(r0.ft, 0.0);
  for (double angle : {0.1, 0.7, 1.5, 3.0, -2.2}) {
    std::vector<Vec2> a, b;
    for (Vec2 v : a0) a.push_back(rotate(v, angle));
    for (Vec2 v : b0) b.push_back(rotate(v, angle));
    Overlap o;
    ASSERT_TRUE(intersect_convex(a, b, o));
    ContactHistory hc = h;
    ContactResult r;
    ContactInput in{&o, {}, 1e-6};
    law.compute(in, p, hc, r);
    EXPECT_NEAR(norm(r.force), norm(r0.force), 1e-9 * norm(r0.force)) << angle;
    const Vec2 expect = rotate(r0.force, angle);
    EXPECT_NEAR(r.force.x, expect.x, 1e-9 * norm(r0.force));
    EXPECT_NEAR(r.force.y, expect.y, 1e-9 * norm(r0.force));
  }
}

// The contacts stage takes the paper's law eight contacts at a time in vector lanes
// (law_lanes.hpp); the scalar law is the definition. On random contacts (sticking and
// sliding, k_t = 0, viscous normal forces that cancel the elastic one, zero and negative
// zero rates, several materials, slots that do not hit, passes of 1..8 slots) each slot
// that hits must have the bits of Eq. (3) and CoulombSpringLaw::compute as
// World::contacts_stage forms them, and the torques cross(c - x, f) add_force forms.
TEST(ContactLaw, LanesGiveTheScalarLawsBits) {
  if (!law_lanes::available()) {
    ::testing::Test::RecordProperty("law_lanes", "not on this CPU: not checked");
    GTEST_SKIP() << "no AVX-512F: the law's lanes do not run here";
  }
  test::SplitMix rng(0x1a7);
  constexpr std::size_t kGrains = 40, kSlots = law_lanes::Results::kCapacity;
  using Row = law_lanes::Chunk::GearRow;
  std::vector<Row> lin(kGrains);
  std::vector<Vec2> vel(kGrains);
  std::vector<double> spin(kGrains);
  std::vector<std::uint16_t> material(kGrains);
  std::size_t slid = 0, stuck = 0, capped_at_zero = 0, at_the_cap = 0, compared = 0;
  for (int round = 0; round < 60; ++round) {
    std::vector<Material> mats(round % 2 ? 3 : 1);
    for (std::size_t m = 0; m < mats.size(); ++m) {
      mats[m].contact.kn = rng.uniform(1e6, 1e9);
      mats[m].contact.kt = m == 2 ? 0.0 : rng.uniform(0.1, 1.0) * mats[m].contact.kn;
      mats[m].contact.mu = rng.uniform(0.0, 1.0);
    }
    const PairTable table(mats);
    for (std::size_t g = 0; g < kGrains; ++g) {
      for (Vec2& r : lin[g]) r = {rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)};
      vel[g] = {rng.uniform(-1e-3, 1e-3), rng.uniform(-1e-3, 1e-3)};
      spin[g] = (g % 7 == 0) ? (g % 2 ? -0.0 : 0.0) : rng.uniform(-1e-2, 1e-2);
      material[g] = static_cast<std::uint16_t>(rng.next() % mats.size());
    }
    const std::size_t n = 1 + rng.next() % kSlots;
    std::vector<Overlap> ov(kSlots);
    bool hit[kSlots];
    std::uint32_t pair[kSlots], first[kSlots], second[kSlots];
    std::vector<ContactHistory> history(kSlots);
    for (std::size_t q = 0; q < kSlots; ++q) {
      const double a = rng.uniform(0.0, 2.0 * M_PI);
      ov[q].centroid = {rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)};
      ov[q].normal = {std::cos(a), std::sin(a)};
      ov[q].depth = rng.uniform(0.0, 1e-4);
      hit[q] = rng.next() % 8 != 0;
      pair[q] = static_cast<std::uint32_t>(kSlots - 1 - q);  // (any order)
      first[q] = static_cast<std::uint32_t>(rng.next() % kGrains);
      second[q] = static_cast<std::uint32_t>(rng.next() % kGrains);
      ContactHistory& h = history[pair[q]];
      h.dx_t = rng.uniform(-1e-5, 1e-5) * (rng.next() % 4 == 0 ? 100.0 : 1.0);
      // Some viscous normal forces outweigh the elastic one (the cap then is 0).
      h.fn_visc = rng.uniform(-1.0, 1.0) * 1e9 * ov[q].depth * (rng.next() % 5 == 0 ? 3.0 : 0.3);
      h.ft_visc = rng.uniform(-1.0, 1.0);
      // A contact of a grain with itself moves no spring (v_t = 0): where it holds none and
      // no normal force, |trial| = cap = 0 exactly, which sticks.
      if (rng.next() % 10 == 0) {
        second[q] = first[q];
        h.dx_t = 0.0;
        if (rng.next() % 2) h.fn_visc = -2.0 * table(material[first[q]], material[first[q]]).kn * ov[q].depth;
      }
    }
    const double dt = rng.uniform(1e-7, 1e-5);
    law_lanes::Results out;
    law_lanes::coulomb_spring({ov.data(), hit, pair, first, second, lin.data(), vel.data(), spin.data(), history.data(),
                               material.data(), table.view(), dt},
                              n, out);
    const CoulombSpringLaw law;
    for (std::size_t q = 0; q < n; ++q) {
      if (!hit[q]) continue;
      const std::uint32_t i = first[q], j = second[q];
      // World::contacts_stage's Eq. (3), then the law.
      const Vec2 li = ov[q].centroid - lin[i][0];
      const Vec2 lj = ov[q].centroid - lin[j][0];
      const Vec2 vi = vel[i] + cross(spin[i], li);
      const Vec2 vj = vel[j] + cross(spin[j], lj);
      ContactHistory h = history[pair[q]];
      ContactResult res;
      law.compute({&ov[q], vi - vj, dt}, table(material[i], material[j]), h, res);
      const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
      ASSERT_EQ(bits(out.fx[q]), bits(res.force.x)) << "round " << round << " slot " << q;
      ASSERT_EQ(bits(out.fy[q]), bits(res.force.y)) << "round " << round << " slot " << q;
      ASSERT_EQ(bits(out.torque_i[q]), bits(cross(li, res.force))) << "round " << round << " slot " << q;
      ASSERT_EQ(bits(out.torque_j[q]), bits(cross(lj, res.force))) << "round " << round << " slot " << q;
      ASSERT_EQ(bits(out.dx_t[q]), bits(h.dx_t)) << "round " << round << " slot " << q;
      ASSERT_EQ(bits(out.energy_normal[q]), bits(res.energy_normal)) << "round " << round << " slot " << q;
      ASSERT_EQ(bits(out.energy_tangential[q]), bits(res.energy_tangential)) << "round " << round << " slot " << q;
      ASSERT_EQ(bits(out.friction_loss[q]), bits(res.friction_loss)) << "round " << round << " slot " << q;
      ASSERT_EQ(((out.sliding[q / 8] >> (q % 8)) & 1u) != 0, res.sliding) << "round " << round << " slot " << q;
      (res.sliding ? slid : stuck) += 1;
      capped_at_zero += res.sliding && h.dx_t == 0.0;
      at_the_cap += !res.sliding && h.dx_t == 0.0 && i == j && res.fn_visc < -res.fn;
      ++compared;
    }
  }
  EXPECT_GT(compared, 2000u);
  EXPECT_GT(slid, 200u);
  EXPECT_GT(stuck, 200u);
  EXPECT_GT(capped_at_zero, 20u);  // k_t = 0 or no normal force: the cap is zero
  EXPECT_GT(at_the_cap, 20u);      // |trial| = cap = 0
}
