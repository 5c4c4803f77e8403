// The flow at the blade: slice solid fractions of a lattice (pi/6 for simple cubic at any window
// offset), the volume-weighted vx of resting and moving layers, and the crossing height.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/metrics/blade_flow.hpp"
#include "lattice.hpp"

namespace {

using ff::Vec3;
using namespace ff::metrics;
constexpr double kR = 10e-6;  // spacing 2R: touching spheres
constexpr double kSpeed = 0.025;

// Simple cubic, 2R apart, x in [-1 mm, 1 mm), 4 cells across the periodic width 8R, 6 layers on
// the bed; the layers from `first_moving` up move at kSpeed along x.
ff::Particles layers(int first_moving) {
  ff::Particles lattice = fftest::lattice(fftest::simple_cubic(), 2 * kR, kR, Vec3(-1e-3, 0, 0), Vec3(1e-3, 8 * kR, 12 * kR));
  ff::Particles p;
  for (std::size_t i = 0; i < lattice.size(); ++i) {
    const int layer = int(std::floor(lattice.x[i].z() / (2 * kR)));
    fftest::add_sphere(p, lattice.x[i], kR, 0, Vec3(layer >= first_moving ? kSpeed : 0.0, 0, 0));
  }
  return p;
}

TEST(BladeFlow, SimpleCubicSlicesArePiOverSixAtAnyWindowOffset) {
  const ff::Particles p = layers(99);
  for (double x0 : {0.0, 0.37 * kR, 1.21 * kR, -3.9 * kR}) {
    // a window of 3 cells along x, slices of R: half a layer each, 12 slices fill the 6 layers
    const SliceProfile f = slice_profile(p, x0, x0 + 6 * kR, 8 * kR, 0.0, kR, 14);
    ASSERT_EQ(f.height.size(), 14u);
    for (int k = 0; k < 12; ++k) {
      EXPECT_NEAR(f.solid_fraction[k], std::numbers::pi / 6, 1e-9) << "x0 " << x0 << " slice " << k;
      EXPECT_NEAR(f.mean_vx[k], 0.0, 1e-15);
      EXPECT_NEAR(f.height[k], (k + 0.5) * kR, 1e-18);
    }
    EXPECT_EQ(f.solid_fraction[12], 0.0);  // above the lattice
    EXPECT_TRUE(std::isnan(f.mean_vx[13]));
    EXPECT_NEAR(solid_height(f, kR, 5 * kR), std::numbers::pi / 6 * 5 * kR, 1e-9 * kR);
    EXPECT_NEAR(solid_height(f, kR, 5.5 * kR), std::numbers::pi / 6 * 5.5 * kR, 1e-9 * kR);  // a cut slice
  }
}

TEST(BladeFlow, RestingAndMovingLayersAndTheirCrossing) {
  const ff::Particles p = layers(2);  // layers 0 and 1 rest (z < 4R), 2-5 move
  const SliceProfile f = slice_profile(p, 0.3 * kR, 8.3 * kR, 8 * kR, 0.0, kR, 14);
  std::vector<double> u;
  for (double vx : f.mean_vx) u.push_back(vx / kSpeed);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(u[k], 0.0, 1e-12);
  for (int k = 4; k < 12; ++k) EXPECT_NEAR(u[k], 1.0, 1e-12);
  // between the mid-heights 3.5 R (at rest) and 4.5 R (moving): half-way, 4 R
  EXPECT_NEAR(first_crossing(f.height, u, 0.5), 4 * kR, 1e-12 * kR);
  EXPECT_NEAR(first_crossing(f.height, u, 0.25), 3.75 * kR, 1e-12 * kR);
  EXPECT_TRUE(std::isnan(first_crossing(f.height, u, 1.5)));  // never reached
  // a bed in the window shifts the heights: the same layers 5R higher give 5R more
  ff::Particles lifted = p;
  for (auto& x : lifted.x) x.z() += 5 * kR;
  const SliceProfile g = slice_profile(lifted, 0.3 * kR, 8.3 * kR, 8 * kR, 5 * kR, kR, 14);
  std::vector<double> ug;
  for (double vx : g.mean_vx) ug.push_back(vx / kSpeed);
  EXPECT_NEAR(first_crossing(g.height, ug, 0.5), 4 * kR, 1e-12 * kR);
}

TEST(BladeFlow, CrossingSkipsEmptySlicesAndStartsAtTheFirstSolid) {
  const double nan = std::nan("");
  EXPECT_NEAR(first_crossing({1, 2, 3, 4}, {0.0, nan, 1.0, 1.0}, 0.5), 2.0, 1e-15);  // 1 -> 3, empty 2 skipped
  EXPECT_EQ(first_crossing({1, 2, 3}, {nan, 0.8, 1.0}, 0.5), 2.0);  // already above in the first slice with solid
  EXPECT_TRUE(std::isnan(first_crossing({1, 2}, {nan, nan}, 0.5)));
}

}  // namespace
