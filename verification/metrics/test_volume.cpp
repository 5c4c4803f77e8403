// Eq. 14: spherical caps, lenses and the exact sphere-box volume against closed forms, and psi
// of simple-cubic and FCC lattices cut by boxes at arbitrary offsets.
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "core/metrics/volume.hpp"
#include "lattice.hpp"
#include "verification/test_support.hpp"

namespace {

using ff::Vec3;
using namespace ff::metrics;
using ff::test_support::kPi;
constexpr double kInf = std::numeric_limits<double>::infinity();
double sphere(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

TEST(Volume, CapClosedForm) {
  const double r = 2.0;
  EXPECT_NEAR(sphere_cap_volume(r, r), 0.5 * sphere(r), 1e-14);
  EXPECT_NEAR(sphere_cap_volume(r, 2.0 * r), sphere(r), 1e-13);
  // a cap cut off by the plane x = c + (r - h): the box beyond it holds the cap
  for (double h : {0.01, 0.3, 1.0, 1.7, 3.2}) {
    const Vec3 c(0.3, -0.2, 0.7);
    const double v = sphere_box_volume(c, r, Vec3(c.x() + r - h, -kInf, -kInf), Vec3(kInf, kInf, kInf));
    EXPECT_NEAR(v / sphere_cap_volume(r, h), 1.0, 1e-9) << "h = " << h;
    // the same cap through the y and z faces (the closed-form slab path for z)
    const double vz = sphere_box_volume(c, r, Vec3(-kInf, -kInf, c.z() + r - h), Vec3(kInf, kInf, kInf));
    EXPECT_NEAR(vz / sphere_cap_volume(r, h), 1.0, 1e-10) << "h = " << h;  // rounding of a difference
    const double vy = sphere_box_volume(c, r, Vec3(-kInf, -kInf, -kInf), Vec3(kInf, c.y() - r + h, kInf));
    EXPECT_NEAR(vy / sphere_cap_volume(r, h), 1.0, 1e-9) << "h = " << h;
  }
}

TEST(Volume, LensIsTwoCaps) {
  for (auto [ra, rb, d] : {std::tuple{1.0, 1.0, 1.5}, {2.0, 1.0, 2.5}, {1.0, 3.0, 3.9}, {1.0, 1.0, 1.999999}}) {
    const double xa = (d * d + ra * ra - rb * rb) / (2.0 * d);  // plane of the intersection circle
    const double expected = sphere_cap_volume(ra, ra - xa) + sphere_cap_volume(rb, rb - (d - xa));
    EXPECT_NEAR(lens_volume(ra, rb, d) / expected, 1.0, 1e-9) << ra << " " << rb << " " << d;
  }
  // equal spheres: pi (4R + d)(2R - d)^2 / 12
  EXPECT_NEAR(lens_volume(1.0, 1.0, 1.2), kPi * 5.2 * 0.64 / 12.0, 1e-14);
  EXPECT_EQ(lens_volume(1.0, 1.0, 2.0), 0.0);
  EXPECT_NEAR(lens_volume(1.0, 3.0, 1.5), sphere(1.0), 1e-14);  // the small one inside
}

TEST(Volume, DiscRectangleAreaPartitions) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int t = 0; t < 200; ++t) {
    const double cx = u(rng), cy = u(rng), rho = 0.2 + std::abs(u(rng)), qx = u(rng), qy = u(rng);
    double total = 0.0;
    for (auto [x0, x1] : {std::pair{-kInf, qx}, {qx, kInf}})
      for (auto [y0, y1] : {std::pair{-kInf, qy}, {qy, kInf}}) total += disc_rectangle_area(cx, cy, rho, x0, x1, y0, y1);
    ASSERT_NEAR(total / (kPi * rho * rho), 1.0, 1e-12);
  }
  // a segment: rho^2 acos(d / rho) - d sqrt(rho^2 - d^2)
  const double rho = 1.3, d = 0.4;
  EXPECT_NEAR(disc_rectangle_area(0.0, 0.0, rho, d, kInf, -kInf, kInf),
              rho * rho * std::acos(d / rho) - d * std::sqrt(rho * rho - d * d), 1e-13);
}

TEST(Volume, SphereBoxOctantsSumToTheSphere) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 1.0;
  for (int t = 0; t < 40; ++t) {
    const Vec3 c(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
    const Vec3 q(u(rng), u(rng), u(rng));  // splits space into 8 boxes around q
    double total = 0.0;
    for (int m = 0; m < 8; ++m) {
      Vec3 lo, hi;
      for (int k = 0; k < 3; ++k) {
        lo[k] = (m >> k & 1) ? q[k] : -kInf;
        hi[k] = (m >> k & 1) ? kInf : q[k];
      }
      total += sphere_box_volume(c, r, lo, hi);
    }
    ASSERT_NEAR(total / sphere(r), 1.0, 1e-9) << "trial " << t;
  }
  // centred on a corner / an edge of a large box: an eighth / a quarter
  EXPECT_NEAR(sphere_box_volume(Vec3(0, 0, 0), r, Vec3(0, 0, 0), Vec3(5, 5, 5)) / sphere(r), 0.125, 1e-9);
  EXPECT_NEAR(sphere_box_volume(Vec3(0, 0, 2), r, Vec3(0, 0, 0), Vec3(5, 5, 5)) / sphere(r), 0.25, 1e-9);
  // a sphere larger than a thin box around its centre: box volume
  EXPECT_NEAR(sphere_box_volume(Vec3(0, 0, 0), r, Vec3(-0.1, -0.2, -0.3), Vec3(0.1, 0.2, 0.3)), 0.2 * 0.4 * 0.6, 1e-12);
}

// psi of a lattice in a box whose sides are whole numbers of lattice periods equals the lattice's
// packing fraction exactly, wherever the box sits (the cut parts outside are replaced by the
// parts of the neighbouring spheres inside): a check of the exact cut to 1e-9.
double lattice_psi(const std::vector<Vec3>& basis, double a, double radius, const Vec3& lo, const Vec3& size,
                   ff::PeriodicBox box = {}) {
  ff::Particles p = fftest::lattice(basis, a, radius, lo - Vec3::Constant(2 * a), lo + size + Vec3::Constant(2 * a));
  if (box.periodic[1]) {  // keep one period in y, wrapped
    ff::Particles q;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.x[i].y() >= box.lo.y() && p.x[i].y() < box.hi.y()) fftest::add_sphere(q, p.x[i], radius);
    p = q;
  }
  const auto pairs = close_pairs(p, box);
  return volume_fraction(p, box, pairs, {lo, lo + size}).psi;
}

TEST(Psi, SimpleCubicCommensurateBoxesAtArbitraryOffsets) {
  const double a = 1e-4, r = 0.5 * a;  // touching spheres
  for (const Vec3& offset : {Vec3(0.237, 0.611, 0.389), Vec3(0.5, 0.0, 0.91), Vec3(0.013, 0.777, 0.402)}) {
    const double psi = lattice_psi(fftest::simple_cubic(), a, r, offset * a, Vec3(6 * a, 5 * a, 4 * a));
    EXPECT_NEAR(psi, kPi / 6.0, 1e-9) << offset.transpose();
  }
  EXPECT_NEAR(kPi / 6.0, 0.5236, 1e-4);
}

TEST(Psi, FccCommensurateBoxesAtArbitraryOffsets) {
  const double a = 1e-4, r = a * std::sqrt(2.0) / 4.0;  // touching along the face diagonals
  for (const Vec3& offset : {Vec3(0.237, 0.611, 0.389), Vec3(0.13, 0.47, 0.05)}) {
    const double psi = lattice_psi(fftest::face_centred_cubic(), a, r, offset * a, Vec3(4 * a, 3 * a, 2 * a));
    EXPECT_NEAR(psi, kPi / (3.0 * std::sqrt(2.0)), 1e-9) << offset.transpose();
  }
  EXPECT_NEAR(kPi / (3.0 * std::sqrt(2.0)), 0.7405, 1e-4);
}

TEST(Psi, PeriodicWidthUsesTheImages) {
  // y periodic over 5 periods; the box spans the full width from an arbitrary origin: spheres cut
  // by the y faces are completed by their images on the other side
  const double a = 1e-4, r = 0.5 * a;
  ff::PeriodicBox box;
  box.lo = Vec3(-1.0, 0.3 * a, -1.0);
  box.hi = Vec3(1.0, 5.3 * a, 1.0);
  box.periodic = {false, true, false};
  const double psi = lattice_psi(fftest::simple_cubic(), a, r, Vec3(0.21 * a, 0.3 * a, 0.66 * a), Vec3(6 * a, 5 * a, 3 * a), box);
  EXPECT_NEAR(psi, kPi / 6.0, 1e-9);
}

TEST(Psi, OverlapLensesAreSubtracted) {
  // R = 0.52 a: every sphere overlaps its 6 neighbours; each lens belongs to two spheres, so a
  // period holds V - 3 V_lens
  const double a = 1e-4, r = 0.52 * a;
  const double expected = (sphere(r) - 3.0 * lens_volume(r, r, a)) / (a * a * a);
  const double psi = lattice_psi(fftest::simple_cubic(), a, r, Vec3(0.31, 0.17, 0.73) * a, Vec3(5 * a, 4 * a, 4 * a));
  EXPECT_NEAR(psi, expected, 1e-9);
  EXPECT_GT(sphere(r) / (a * a * a) - psi, 0.003);  // the lenses matter here
}

TEST(Psi, NonCommensurateBoxWithinTheBoundaryBound) {
  // Box sides L_k = n_k a + f_k: only the slabs of thickness f_k < a deviate, so
  // |psi - pi/6| <= sum_k (f_k / L_k) * max|phi(plane) - pi/6| with the plane fraction phi in
  // [0, pi/4]: tolerance sum_k f_k / L_k * pi/4.
  const double a = 1e-4, r = 0.5 * a;
  const Vec3 size(12.37 * a, 10.71 * a, 8.23 * a);
  const double bound = (0.37 / 12.37 + 0.71 / 10.71 + 0.23 / 8.23) * kPi / 4.0;
  const double psi = lattice_psi(fftest::simple_cubic(), a, r, Vec3(0.41, 0.09, 0.55) * a, size);
  EXPECT_NEAR(psi, kPi / 6.0, bound);
  std::printf("[ measured ] SC non-commensurate box: psi = %.6f, |psi - pi/6| = %.2e (bound %.2e)\n", psi,
              std::abs(psi - kPi / 6.0), bound);
}

}  // namespace
