// alpha: measurement spheres inside an FCC lattice (12), a monolayer on the bed (4 + the bed), and
// the two pair sets: within the interaction range (gap <= zmax = Req/4) and overlapping only.
#include <gtest/gtest.h>

#include "core/metrics/coordination.hpp"
#include "lattice.hpp"

namespace {

using ff::Vec3;
using namespace ff::metrics;

TEST(Alpha, FccInteriorIsTwelve) {
  const double a = 1e-4;
  const double r = a * std::sqrt(2.0) / 4.0 * (1.0 + 1e-6);  // every neighbour pair overlaps slightly
  const ff::Particles p = fftest::lattice(fftest::face_centred_cubic(), a, r, Vec3::Constant(-3 * a), Vec3::Constant(9 * a));
  const ff::PeriodicBox box;
  const auto counts = contact_counts(p, close_pairs(p, box), {});
  Region footprint{Vec3(0.3 * a, 0.1 * a, 0), Vec3(5.3 * a, 5.1 * a, 0)};
  const double rm = a;  // hb = 2a
  const Coordination c = coordination_number(p, box, counts, footprint, rm, 3.0 * a);
  EXPECT_EQ(c.spheres, 4);  // floor(5a / 2a) per axis
  EXPECT_EQ(c.spheres_used, 4);
  EXPECT_DOUBLE_EQ(c.alpha, 12.0);
}

TEST(Alpha, MonolayerOnTheBedCountsTheWall) {
  // a square monolayer of spheres overlapping their 4 neighbours and the bed: 5 contacts each
  const double a = 1e-4, r = 0.5 * a * (1.0 + 1e-6);
  ff::Particles p;
  for (int i = 0; i < 12; ++i)
    for (int j = 0; j < 10; ++j) fftest::add_sphere(p, Vec3((i + 0.5) * a, (j + 0.5) * a, 0.5 * a), r);
  ff::PeriodicBox box;
  box.lo = Vec3(0, 0, 0);
  box.hi = Vec3(12 * a, 10 * a, 1);
  box.periodic = {false, true, false};  // the y neighbours wrap
  ff::Wall bed;
  bed.name = "bed";
  const auto counts = contact_counts(p, close_pairs(p, box), {bed});
  const Coordination c = coordination_number(p, box, counts, {Vec3(2 * a, 0, 0), Vec3(10 * a, 10 * a, a)}, 0.5 * a, 0.5 * a);
  EXPECT_EQ(c.spheres, 8 * 10);
  EXPECT_EQ(c.spheres_used, 80);
  EXPECT_DOUBLE_EQ(c.alpha, 5.0);
  // without the bed wall, 4
  const auto no_bed = contact_counts(p, close_pairs(p, box), {});
  EXPECT_DOUBLE_EQ(coordination_number(p, box, no_bed, {Vec3(2 * a, 0, 0), Vec3(10 * a, 10 * a, a)}, 0.5 * a, 0.5 * a).alpha, 4.0);
  // over all particles: the two end columns (x not periodic) have 3 neighbours
  EXPECT_DOUBLE_EQ(mean_contact_count(counts), (120.0 * 5.0 - 20.0) / 120.0);
}

// FCC with the nearest neighbours at surface gap g: within range for g <= Req/4 (Req = r/2), so
// 12 interactions and no overlap; beyond it, none of either. Next neighbours are far beyond zmax.
double fcc_alpha(double gap_over_req, bool within_range) {
  const double a = 1e-4;
  const double r = a / std::sqrt(2.0) / (2.0 + 0.5 * gap_over_req);  // 2r + g = a / sqrt 2, g = gap_over_req r / 2
  const ff::Particles p = fftest::lattice(fftest::face_centred_cubic(), a, r, Vec3::Constant(-3 * a), Vec3::Constant(9 * a));
  const ff::PeriodicBox box;
  const auto pairs = close_pairs(p, box);
  const auto counts = within_range ? interaction_counts(p, pairs, {}) : contact_counts(p, pairs, {});
  const Coordination c = coordination_number(p, box, counts, {Vec3(0.3 * a, 0.1 * a, 0), Vec3(5.3 * a, 5.1 * a, 0)}, a, 3.0 * a);
  EXPECT_EQ(c.spheres_used, 4);
  return c.alpha;
}

TEST(Alpha, WithinRangeCountsGapsUpToZmaxAndOverlapOnlyDoesNot) {
  EXPECT_DOUBLE_EQ(fcc_alpha(0.2, true), 12.0);
  EXPECT_DOUBLE_EQ(fcc_alpha(0.2, false), 0.0);
  EXPECT_DOUBLE_EQ(fcc_alpha(0.3, true), 0.0);  // gap 0.3 Req > zmax = 0.25 Req
  EXPECT_DOUBLE_EQ(fcc_alpha(0.3, false), 0.0);
}

TEST(Alpha, WithinRangeCountsTheBedWithinAQuarterRadius) {
  // a square monolayer at gaps 0.1 Req from its 4 neighbours, 0.1 R above the bed: 4 + 1
  // interactions within range, no contact; raised to 0.3 R the bed drops out (zmax = R/4)
  const double a = 1e-4, r = a / 2.05;  // 2r + 0.05 r = a: the gap is 0.05 r = 0.1 Req
  for (const double lift : {0.1, 0.3}) {
    ff::Particles p;
    for (int i = 0; i < 12; ++i)
      for (int j = 0; j < 10; ++j) fftest::add_sphere(p, Vec3((i + 0.5) * a, (j + 0.5) * a, (1.0 + lift) * r), r);
    ff::PeriodicBox box;
    box.lo = Vec3(0, 0, 0);
    box.hi = Vec3(12 * a, 10 * a, 1);
    box.periodic = {false, true, false};
    ff::Wall bed;
    bed.name = "bed";
    const auto pairs = close_pairs(p, box);
    const Region footprint{Vec3(2 * a, 0, 0), Vec3(10 * a, 10 * a, a)};
    const Coordination range = coordination_number(p, box, interaction_counts(p, pairs, {bed}), footprint, 0.5 * a, 0.5 * a);
    const Coordination overlap = coordination_number(p, box, contact_counts(p, pairs, {bed}), footprint, 0.5 * a, 0.5 * a);
    EXPECT_EQ(range.spheres_used, 80) << lift;
    EXPECT_DOUBLE_EQ(range.alpha, lift < 0.25 ? 5.0 : 4.0) << lift;
    EXPECT_DOUBLE_EQ(overlap.alpha, 0.0) << lift;
  }
}

TEST(Alpha, EmptySpheresAreLeftOut) {
  const double a = 1e-4;
  ff::Particles p;
  fftest::add_sphere(p, Vec3(a, a, a), 0.5 * a);
  fftest::add_sphere(p, Vec3(2 * a - 1e-9, a, a), 0.5 * a);  // overlaps the first
  const ff::PeriodicBox box;
  const auto counts = contact_counts(p, close_pairs(p, box), {});
  const Coordination c = coordination_number(p, box, counts, {Vec3(0, 0, 0), Vec3(8 * a, 8 * a, 0)}, a, a);
  EXPECT_EQ(c.spheres, 16);
  EXPECT_EQ(c.spheres_used, 1);  // both centres lie in the sphere at (a, a)
  EXPECT_DOUBLE_EQ(c.alpha, 1.0);
}

}  // namespace
