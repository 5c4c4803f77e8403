// Engine::touching_contacts, the source of the contact files: each touching pair with the force
// the step applied to it, against the linear normal law (Eq. 1, 2) and against the particles'
// own forces; wall contacts are not listed; nothing to report right after a resume.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "core/engine/engine.hpp"

namespace {

using namespace ff;

constexpr double kR1 = 20e-6, kR2 = 30e-6;
constexpr double kOverlap = 0.1e-6;  // 0.5% of the smaller radius, inside the overlap tolerance

model::Laws no_adhesion() {
  model::Laws laws;
  laws.adhesion = false;  // the touching force alone (no vdW tail on the apart pairs either)
  return laws;
}

EngineOptions options() {
  EngineOptions o;
  o.dt = 1e-9;
  return o;
}

// Two spheres at rest overlapping by kOverlap along x; `periodic`: the pair straddles the box's
// periodic x boundary (a near hi, b's image beyond it).
World pair_world(bool periodic, const Vec3& velocity_b = Vec3::Zero()) {
  World w;
  w.gravity = Vec3::Zero();
  w.species = {model::Material{}};
  w.wall_materials = {model::Material{}};
  w.box.lo = Vec3(0, 0, 0);
  w.box.hi = Vec3(400e-6, 400e-6, 400e-6);
  w.box.periodic = {periodic, false, false};
  const double xa = periodic ? 390e-6 : 100e-6;
  Vec3 xb(xa + kR1 + kR2 - kOverlap, 200e-6, 200e-6);
  if (periodic) xb.x() -= 400e-6;  // stored wrapped, at the box's other end
  w.particles.add(0, 0, kR1, 5500.0, Vec3(xa, 200e-6, 200e-6), Vec3::Zero(), Vec3::Zero());
  w.particles.add(1, 0, kR2, 5500.0, xb, velocity_b, Vec3::Zero());
  return w;
}

Vec3 force_of(const Engine& e, std::int64_t id) { return e.world().particles.f[e.index_of(id)]; }

TEST(ContactOutput, NormalForceIsTheLinearSpringOfEq1AndTheLineJoinsTheCentres) {
  for (const bool periodic : {false, true}) {
    const Engine e(pair_world(periodic), no_adhesion(), options());  // forces primed at rest
    const std::vector<PairContact> contacts = e.touching_contacts();
    ASSERT_EQ(contacts.size(), 1u) << periodic;
    const PairContact& c = contacts[0];
    // Eq. 1, 2 at rest: Fn = kn delta, kn = 2 E_c (Ra + Rb) (E_c of one material mixed with itself)
    const double expected = 2.0 * model::Material{}.modulus * (kR1 + kR2) * kOverlap;
    EXPECT_NEAR(c.normal_force, expected, 1e-9 * expected) << periodic;  // the overlap's rounding
    EXPECT_NEAR(c.overlap, kOverlap, 1e-9 * kOverlap);
    EXPECT_NEAR(std::abs(c.normal.x()), 1.0, 1e-15);  // either particle may be the pair's row
    EXPECT_TRUE(c.normal.isApprox((c.b - c.a).normalized(), 1e-15));
    // the line joins the two centres, b at its image nearest a
    const Particles& p = e.world().particles;
    const Vec3 xa = p.x[e.index_of(c.id_a)], xb = p.x[e.index_of(c.id_b)];
    EXPECT_EQ(c.a, e.world().box.wrap(xa));
    EXPECT_NEAR((c.b - c.a).norm(), kR1 + kR2 - kOverlap, 1e-15);
    EXPECT_EQ(e.world().box.wrap(c.b).isApprox(xb, 1e-12), true) << periodic;
    // the force the engine applied: the partner's whole force, the row particle's opposite
    EXPECT_EQ(c.force_on_b, force_of(e, c.id_b));
    EXPECT_EQ(-c.force_on_b, force_of(e, c.id_a));
  }
}

TEST(ContactOutput, ForceIsWhatTheStepApplied) {
  // b slides along y: a tangential force joins the normal one
  Engine e(pair_world(false, Vec3(0, 0.05, 0)), no_adhesion(), options());
  for (int s = 0; s < 20; ++s) {
    e.step();
    const std::vector<PairContact> contacts = e.touching_contacts();
    ASSERT_EQ(contacts.size(), 1u);
    const PairContact& c = contacts[0];
    EXPECT_EQ(c.force_on_b, force_of(e, c.id_b)) << s;
    EXPECT_EQ(-c.force_on_b, force_of(e, c.id_a)) << s;
    EXPECT_GT(c.normal_force, 0.0);
    const Vec3 tangential = c.force_on_b - c.normal_force * c.normal;
    EXPECT_GT(std::abs(tangential.y()), 1e-3 * c.normal_force) << s;
    EXPECT_NEAR(tangential.dot(c.normal), 0.0, 1e-12 * c.force_on_b.norm());
  }
}

TEST(ContactOutput, ApartPairsAndWallContactsAreNotListed) {
  World w = pair_world(false);
  w.particles.x[1].x() += 2 * kOverlap;  // apart
  Wall floor;
  floor.point = Vec3::Zero();
  floor.normal = Vec3::UnitZ();
  w.walls.push_back(floor);
  w.particles.add(2, 0, kR1, 5500.0, Vec3(300e-6, 100e-6, kR1 - kOverlap), Vec3::Zero(), Vec3::Zero());
  const Engine e(std::move(w), no_adhesion(), options());
  EXPECT_TRUE(e.touching_contacts().empty());
  EXPECT_GT(force_of(e, 2).z(), 0.0);  // the floor pushes, unlisted
}

TEST(ContactOutput, NothingToReportBetweenAResumeAndItsFirstStep) {
  Engine e(pair_world(false), no_adhesion(), options());
  e.step();
  Engine resumed(e.world(), no_adhesion(), options(), e.checkpoint());
  EXPECT_FALSE(resumed.forces_current());
  EXPECT_THROW(resumed.touching_contacts(), std::logic_error);
  e.step();
  resumed.step();
  ASSERT_TRUE(resumed.forces_current());
  ASSERT_EQ(resumed.touching_contacts().size(), 1u);
  EXPECT_EQ(resumed.touching_contacts()[0].force_on_b, e.touching_contacts()[0].force_on_b);
}

}  // namespace
