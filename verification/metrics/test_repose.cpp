// Repose angle of a synthetic cone within 1 degree, by the profile fit and by atan(2H/D).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/metrics/repose.hpp"
#include "lattice.hpp"

namespace {

using ff::Vec3;
using namespace ff::metrics;
constexpr double kDeg = 180.0 / std::numbers::pi;

TEST(Repose, SyntheticConeWithinOneDegree) {
  for (double angle : {25.0, 32.0, 40.0}) {
    const double phi = angle / kDeg, base = 1e-3, r = 20e-6, t = std::tan(phi);
    const Vec3 axis(1e-4, -2e-4, 0.0);
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    ff::Particles p;
    for (int k = 0; k < 20000; ++k) {  // uniform over the base area
      const double rr = base * std::sqrt(u(rng)), a = 2 * std::numbers::pi * u(rng);
      const double top = (base - rr) * t;  // tops on the cone surface ...
      const double depth = k % 2 ? 0.0 : u(rng) * top;  // ... and half of them buried inside
      const double z = std::max(r, top - r - depth);
      fftest::add_sphere(p, axis + Vec3(rr * std::cos(a), rr * std::sin(a), z), r);
    }
    const ReposeAngle ra = repose_angle(p, axis, 0.0, 89e-6, 0.1, 0.9);
    EXPECT_NEAR(ra.angle_fit * kDeg, angle, 1.0) << angle;
    EXPECT_NEAR(ra.angle_2h_d * kDeg, angle, 1.0) << angle;
    EXPECT_GE(ra.fit_bins, 8);
    std::printf("[ measured ] cone %.0f deg: fit %.3f deg, atan(2H/D) %.3f deg (H %.1f um, D %.1f um)\n", angle,
                ra.angle_fit * kDeg, ra.angle_2h_d * kDeg, ra.height * 1e6, ra.base_diameter * 1e6);
  }
}

TEST(Repose, RetainedFractionCountsCentresWithinTheRadius) {
  // 3 centres inside a 100 um radius about (1e-4, -2e-4), 3 beyond it (one just beyond)
  const Vec3 axis(1e-4, -2e-4, 0.0);
  ff::Particles p;
  for (const Vec3& d : {Vec3(0, 0, 5e-5), Vec3(50e-6, 50e-6, 1e-5), Vec3(-99e-6, 0, 2e-4), Vec3(0, 101e-6, 1e-5),
                        Vec3(80e-6, 80e-6, 1e-5), Vec3(-300e-6, 10e-6, 1e-5)})
    fftest::add_sphere(p, axis + d, 10e-6);
  EXPECT_DOUBLE_EQ(retained_fraction(p, axis, 100e-6), 3.0 / 6.0);
  EXPECT_DOUBLE_EQ(retained_fraction(p, axis, 1.0), 1.0);
  EXPECT_TRUE(std::isnan(retained_fraction(ff::Particles{}, axis, 1.0)));
}

}  // namespace
