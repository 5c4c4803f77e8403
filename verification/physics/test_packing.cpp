// Random insertion without overlap (periodic axes wrap) and deposition to a kinetic-energy
// threshold.
#include <gtest/gtest.h>

#include <cmath>

#include "core/cases/deposition.hpp"
#include "core/cases/packing.hpp"

namespace ff::cases {
namespace {

PeriodicBox periodic_y_box() {
  PeriodicBox box;
  box.lo = Vec3(0, 0, 0);
  box.hi = Vec3(1e-3, 0.8e-3, 1e-3);
  box.periodic = {false, true, false};
  return box;
}

std::vector<double> radii(int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> r(10e-6, 40e-6);
  std::vector<double> out(n);
  for (double& x : out) x = r(rng);
  return out;
}

TEST(Packing, NoOverlapInsideTheRegionAcrossThePeriodicAxis) {
  const PeriodicBox box = periodic_y_box();
  std::mt19937_64 rng(11);
  const auto r = radii(1500, rng);
  const auto x = insert_without_overlap(r, box.lo, box.hi, box, rng);
  int across = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    for (int k : {0, 2}) {  // wholly inside along the bounded axes
      EXPECT_GE(x[i][k] - r[i], box.lo[k]);
      EXPECT_LE(x[i][k] + r[i], box.hi[k]);
    }
    EXPECT_GE(x[i].y(), box.lo.y());
    EXPECT_LT(x[i].y(), box.hi.y());
    for (std::size_t j = i + 1; j < r.size(); ++j) {
      const Vec3 d = box.minimum_image(x[j] - x[i]);
      ASSERT_GE(d.norm(), r[i] + r[j]) << i << " " << j;
      if (std::abs((x[j] - x[i]).y()) > 0.5 * 0.8e-3 && d.norm() < r[i] + r[j] + 20e-6) ++across;
    }
  }
  EXPECT_GT(across, 0) << "no near neighbours across the periodic boundary: the test saw nothing";
}

TEST(Packing, SameSeedSamePositionsAndTooDenseIsRefused) {
  const PeriodicBox box = periodic_y_box();
  std::mt19937_64 a(5), b(5);
  const auto ra = radii(300, a), rb = radii(300, b);
  EXPECT_EQ(insert_without_overlap(ra, box.lo, box.hi, box, a), insert_without_overlap(rb, box.lo, box.hi, box, b));
  std::mt19937_64 rng(1);
  const std::vector<double> big(2000, 40e-6);  // solid fraction 0.67: beyond random insertion
  EXPECT_THROW(insert_without_overlap(big, box.lo, box.hi, box, rng, 200), std::runtime_error);
}

TEST(Deposition, APileSettlesBelowTheThresholdAndSaysWhenItDoesNot) {
  PeriodicBox box = periodic_y_box();
  box.hi.z() = 0.4e-3;
  std::mt19937_64 rng(3);
  const auto r = radii(150, rng);
  const auto x = insert_without_overlap(r, box.lo, box.hi, box, rng);
  World w;
  model::Material steel;
  steel.name = "steel";
  w.species = {steel};
  w.wall_materials = {steel};
  w.box = box;
  for (std::size_t i = 0; i < r.size(); ++i) w.particles.add(std::int64_t(i), 0, r[i], 5500.0, x[i], Vec3::Zero(), Vec3::Zero());
  Wall floor, lo, hi;
  floor.name = "floor";
  lo.name = "x_lo";
  lo.normal = Vec3::UnitX();
  hi.name = "x_hi";
  hi.point = Vec3(1e-3, 0, 0);
  hi.normal = -Vec3::UnitX();
  w.walls = {floor, lo, hi};
  model::Laws laws;
  EngineOptions o;
  o.dt = 0.2 * timestep_bound(w, laws).dt_critical;
  o.track_energy = false;

  Engine short_run(w, laws, o);
  const SettleResult cut = settle(short_run, 1e-30, 0.0, 50 * o.dt, 10, 1e9);
  EXPECT_FALSE(cut.settled);  // 50 steps of falling: far from rest

  Engine e(w, laws, o);
  // J per particle, ~1 cm/s for a 25 um particle: the pile reaches it ~15 ms after release
  // (measured: KE peaks at 4e-13 J at 5 ms, falls to 4e-14 J at 11 ms and 5e-16 J at 41 ms)
  const double threshold = 2e-14;
  const double fall = std::sqrt(2.0 * box.hi.z() / 9.81);
  const SettleResult done = settle(e, threshold, fall, 0.03, 200, 1e9);
  ASSERT_TRUE(done.settled) << done.mean_kinetic_energy;
  EXPECT_LT(done.mean_kinetic_energy, threshold);
  EXPECT_LT(mean_kinetic_energy(e.world().particles), threshold);
  EXPECT_GE(e.time(), fall);  // not taken as settled at rest before it fell
  for (const Vec3& p : e.world().particles.x) EXPECT_LT(p.z(), box.hi.z());  // it fell onto the floor
}

}  // namespace
}  // namespace ff::cases
