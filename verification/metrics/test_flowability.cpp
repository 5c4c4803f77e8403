// gamma_f, gamma_e (Eq. 17, 21) of hand-built pairs and a small cluster, computed by hand.
#include <gtest/gtest.h>

#include <numbers>

#include "core/metrics/flowability.hpp"
#include "core/metrics/pile.hpp"
#include "lattice.hpp"

namespace {

using ff::Vec3;
using namespace ff::metrics;
constexpr double kG = 9.81;
double mass(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r * 5500.0; }

ff::Wall bed_plane() {
  ff::Wall w;
  w.name = "bed";
  return w;
}

TEST(Flowability, OnePairByHand) {
  const double ra = 20e-6, rb = 10e-6, gap = 1e-9;
  ff::Particles p;
  fftest::add_sphere(p, Vec3(0, 0, 100e-6), ra);
  fftest::add_sphere(p, Vec3(ra + rb + gap, 0, 100e-6), rb);
  fftest::add_sphere(p, Vec3(0, 0, 200e-6), rb);  // gap 170 um: no interaction
  const ff::PeriodicBox box;
  const std::vector<ff::model::Material> species{ff::model::Material{}};
  const ff::Wall bed = bed_plane();
  const std::vector<char> pile(3, 1);
  const auto k = pile_interactions(p, close_pairs(p, box), pile, species, &bed, ff::model::Material{});
  ASSERT_EQ(k.size(), 1u);
  const double A = 1.6e-19, z0 = 0.7e-9, req = ra * rb / (ra + rb);
  EXPECT_NEAR(k[0].req, req, 1e-20);
  const Flowability f = flowability(p, pile, k, kG, Vec3::Zero(), Vec3::UnitZ());
  const double force = A * req / (6 * z0 * z0);
  const double well = A * req / (12 * z0) + A * req / 6 * (1 / z0 - 4 / req);
  const double weight = (mass(ra) + 2 * mass(rb)) * kG;
  const double potential = (mass(ra) + mass(rb)) * kG * 100e-6 + mass(rb) * kG * 200e-6;
  EXPECT_NEAR(f.gamma_f / (force / weight), 1.0, 1e-12);
  EXPECT_NEAR(f.gamma_e / (well / potential), 1.0, 1e-12);
}

TEST(Flowability, GapBeyondZmaxIsNoInteraction) {
  const double r = 20e-6;  // Req = 10 um, zmax = 2.5 um
  for (auto [gap, expected] : {std::pair{2.49e-6, 1u}, {2.51e-6, 0u}, {-1e-9, 1u}}) {
    ff::Particles p;
    fftest::add_sphere(p, Vec3(0, 0, 1e-3), r);
    fftest::add_sphere(p, Vec3(2 * r + gap, 0, 1e-3), r);
    const auto k = pile_interactions(p, close_pairs(p, {}), {1, 1}, {ff::model::Material{}}, nullptr, {});
    EXPECT_EQ(k.size(), expected) << "gap " << gap;
  }
}

TEST(Flowability, MixedMaterialsUseTheModelsMixing) {
  ff::model::Material a, b;
  a.hamaker = 1e-19; a.z0 = 0.5e-9;
  b.hamaker = 4e-19; b.z0 = 0.9e-9;
  const double r = 15e-6;
  ff::Particles p;
  fftest::add_sphere(p, Vec3(0, 0, 1e-3), r, 0);
  fftest::add_sphere(p, Vec3(2 * r, 0, 1e-3), r, 1);
  const auto k = pile_interactions(p, close_pairs(p, {}), {1, 1}, {a, b}, nullptr, {});
  ASSERT_EQ(k.size(), 1u);
  EXPECT_NEAR(k[0].hamaker, 2e-19, 1e-33);  // sqrt(A1 A2)
  EXPECT_NEAR(k[0].z0, 0.7e-9, 1e-22);      // the mean (core/model mix)
}

TEST(Flowability, ClusterOnTheBedByHand) {
  // three equal spheres in a triangle, touching each other and the bed (1 nm overlaps), and a
  // fourth far away in the pile, one more outside the pile touching the first
  const double r = 15e-6, s = 2 * r - 1e-9, z = r - 1e-9;
  ff::Particles p;
  fftest::add_sphere(p, Vec3(0, 0, z), r);
  fftest::add_sphere(p, Vec3(s, 0, z), r);
  fftest::add_sphere(p, Vec3(0.5 * s, s * std::sqrt(3.0) / 2, z), r);
  fftest::add_sphere(p, Vec3(1e-3, 0, 300e-6), r);
  fftest::add_sphere(p, Vec3(-s, 0, z), r);  // outside the pile
  const std::vector<char> pile{1, 1, 1, 1, 0};
  const ff::Wall bed = bed_plane();
  const auto k = pile_interactions(p, close_pairs(p, {}), pile, {ff::model::Material{}}, &bed, ff::model::Material{});
  ASSERT_EQ(k.size(), 6u);  // 3 pairs (Req = R/2), 3 on the bed (Req = R)
  const double A = 1.6e-19, z0 = 0.7e-9;
  auto force = [&](double req) { return A * req / (6 * z0 * z0); };
  auto well = [&](double req) { return A * req / (12 * z0) + A * req / 6 * (1 / z0 - 4 / req); };
  const double m = mass(r);
  const Flowability f = flowability(p, pile, k, kG, Vec3::Zero(), Vec3::UnitZ());
  EXPECT_EQ(f.bed_interactions, 3);
  EXPECT_EQ(f.particles, 4);
  EXPECT_NEAR(f.gamma_f / ((3 * force(r / 2) + 3 * force(r)) / (4 * m * kG)), 1.0, 1e-12);
  EXPECT_NEAR(f.gamma_e / ((3 * well(r / 2) + 3 * well(r)) / (m * kG * (3 * z + 300e-6))), 1.0, 1e-12);
}

TEST(Pile, LambdaAndComovingFraction) {
  ff::Particles p;
  for (int i = 0; i < 6; ++i) fftest::add_sphere(p, Vec3(i * 1e-4, 0, 0), 1e-5, i < 4 ? 0 : 1, Vec3(i < 3 ? 0.03 : 0.0, 0, 0));
  fftest::add_sphere(p, Vec3(1, 0, 0), 1e-5, 1, Vec3(1, 0, 0));  // not in the pile
  const std::vector<char> pile{1, 1, 1, 1, 1, 1, 0};
  const PileComposition c = pile_composition(p, pile, 0.9 * 0.025);
  EXPECT_DOUBLE_EQ(c.lambda, 2.0);
  EXPECT_DOUBLE_EQ(c.comoving_fraction, 0.5);
  EXPECT_TRUE(std::isnan(pile_composition(p, {1, 1, 0, 0, 0, 0, 0}, 0.0).lambda));  // no fines
}

}  // namespace
