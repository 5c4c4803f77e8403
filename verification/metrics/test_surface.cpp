// xi, coverage and the mean top (Eq. 15, 16): a flat monolayer lattice (closed form) and a random monolayer
// (the Boolean model's nearest-centre law).
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "core/metrics/surface.hpp"
#include "lattice.hpp"
#include "verification/test_support.hpp"

namespace {

using ff::Vec3;
using namespace ff::metrics;
using ff::test_support::kPi;

// Rays at a quarter of the lattice spacing: offsets +-R/4 and +-3R/4 from a centre in x and y.
// r^2 = R^2/8 (4 rays of 16), 5R^2/8 (8 rays) or 9R^2/8 (4 rays: miss, bare bed):
// h = R + sqrt(R^2 - r^2) for the hits.
struct Expected {
  double xi, coverage, mean;
};
Expected monolayer_closed_form(double r, double d50, int cells) {
  const double h1 = r + r * std::sqrt(7.0 / 8.0), h2 = r + r * std::sqrt(3.0 / 8.0);
  const double n = 16.0 * cells;
  const double mean = (4.0 * h1 + 8.0 * h2) / 16.0;
  const double ss = cells * (4.0 * (h1 - mean) * (h1 - mean) + 8.0 * (h2 - mean) * (h2 - mean) + 4.0 * mean * mean);
  return {std::sqrt(ss / (n - 1.0)) / d50, 0.75, mean};
}

TEST(Roughness, FlatMonolayerLatticeClosedForm) {
  const double r = 20e-6, a = 2.0 * r, d50 = a / 2.0;  // nx = 2 lb / d50 = 4 rays per spacing
  ff::Particles p;
  for (int i = -1; i < 11; ++i)
    for (int j = 0; j < 6; ++j) fftest::add_sphere(p, Vec3((i + 0.5) * a, (j + 0.5) * a, r), r);
  ff::PeriodicBox box;
  box.lo = Vec3(-1, 0, 0);
  box.hi = Vec3(1, 6 * a, 1);
  box.periodic = {false, true, false};
  const Roughness s = surface_roughness(p, box, {Vec3(0, 0, 0), Vec3(10 * a, 6 * a, 0)}, 0.0, d50);
  EXPECT_EQ(s.nx, 40);
  EXPECT_EQ(s.ny, 24);
  const Expected e = monolayer_closed_form(r, d50, 60);
  EXPECT_NEAR(s.xi, e.xi, 1e-12);
  EXPECT_DOUBLE_EQ(s.coverage, e.coverage);
  EXPECT_NEAR(s.mean_elevation, e.mean, 1e-12 * r);
  // shifted by half a ray spacing in y across the periodic seam: the same surface
  ff::Particles q = p;
  for (auto& x : q.x) x.y() = std::fmod(x.y() + 0.5 * a, 6 * a);
  const Roughness t = surface_roughness(q, box, {Vec3(0, 0.5 * a, 0), Vec3(10 * a, 6.5 * a, 0)}, 0.0, d50);
  EXPECT_NEAR(t.xi, e.xi, 1e-12);
  EXPECT_DOUBLE_EQ(t.coverage, 0.75);
  EXPECT_NEAR(t.mean_elevation, e.mean, 1e-12 * r);
}

TEST(Roughness, RandomMonolayerMatchesTheBooleanModel) {
  // Centres uniform (Poisson, density lambda) at z = R, overlaps allowed. Along a ray the highest
  // top is that of the nearest centre, at distance r with P(r_min > r) = exp(-lambda pi r^2):
  // coverage = 1 - exp(-lambda pi R^2), and the moments of h = R + sqrt(R^2 - r^2) (r < R) follow
  // by quadrature of that law.
  const double r = 10e-6, side = 120 * r, d50 = 0.5 * r;
  const double lambda = -std::log(1.0 - 0.6) / (kPi * r * r);  // coverage 0.6
  std::mt19937_64 rng(2024);
  const double ext = side + 2 * r;
  std::poisson_distribution<int> count(lambda * ext * ext);
  std::uniform_real_distribution<double> u(-r, side + r);
  ff::Particles p;
  for (int n = count(rng), k = 0; k < n; ++k) fftest::add_sphere(p, Vec3(u(rng), u(rng), r), r);
  const ff::PeriodicBox box;
  const Roughness s = surface_roughness(p, box, {Vec3(0, 0, 0), Vec3(side, side, 0)}, 0.0, d50);
  double m1 = 0.0, m2 = 0.0;
  const int steps = 200000;
  for (int k = 0; k < steps; ++k) {  // midpoint rule over r in [0, R]
    const double x = (k + 0.5) * r / steps;
    const double density = 2.0 * kPi * lambda * x * std::exp(-lambda * kPi * x * x);
    const double h = r + std::sqrt(r * r - x * x);
    m1 += h * density * r / steps;
    m2 += h * h * density * r / steps;
  }
  const double xi = std::sqrt(m2 - m1 * m1) / d50;
  // seed-to-seed spread of this window measured over 20 seeds: coverage sd 0.0067, xi sd 0.22%;
  // tolerances 3 and 4.5 of those
  EXPECT_NEAR(s.coverage, 0.6, 0.02);
  EXPECT_NEAR(s.xi / xi, 1.0, 0.01);
  EXPECT_NEAR(s.mean_elevation / m1, 1.0, 0.03);
  std::printf("[ measured ] random monolayer: coverage %.4f (0.6), xi %.4f (%.4f)\n", s.coverage, s.xi, xi);
}

TEST(Roughness, BareBedAndRayCounts) {
  const ff::Particles p;
  const ff::PeriodicBox box;
  const Roughness s = surface_roughness(p, box, {Vec3(0, 0, 0), Vec3(1.24e-3, 0.5e-3, 0)}, 0.0, 89e-6);
  EXPECT_EQ(s.nx, 28);  // round(27.87)
  EXPECT_EQ(s.ny, 11);  // round(11.24)
  EXPECT_EQ(s.coverage, 0.0);
  EXPECT_EQ(s.xi, 0.0);
  EXPECT_EQ(s.mean_elevation, 0.0);
}

}  // namespace
