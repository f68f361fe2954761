// The contact law under prescribed motion (Eqs. 1, 2, 5), against closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "polydem/contact_law.hpp"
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
