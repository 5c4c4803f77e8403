// PI (Eq. 18-20): a Poisson pattern gives 1, a clustered one clearly more.
#include <gtest/gtest.h>

#include <random>

#include "core/metrics/projection_index.hpp"

namespace {

using namespace ff::metrics;

TEST(ProjectionIndex, SpacingScvByHand) {
  // spacings 1 and 2: mean 1.5, sample variance 0.5
  EXPECT_NEAR(spacing_scv({3.0, 0.0, 1.0}), 0.5 / 2.25, 1e-15);
  EXPECT_NEAR(spacing_scv({0.0, 1.0, 2.0, 3.0}), 0.0, 1e-15);
  EXPECT_THROW(spacing_scv({0.0, 1.0}), std::invalid_argument);
}

TEST(ProjectionIndex, PoissonPatternIsOne) {
  std::mt19937_64 rng(7);
  const double lx = 3e-3, ly = 1e-3;  // a strip, like the sampling region
  std::uniform_real_distribution<double> ux(0.0, lx), uy(0.0, ly);
  std::vector<std::array<double, 2>> pts(20000);
  for (auto& q : pts) q = {ux(rng), uy(rng)};
  const ProjectionIndex pi = projection_index(pts, {0.0, 0.0}, {lx, ly});
  EXPECT_EQ(pi.count, 20000);
  EXPECT_NEAR(pi.pi, 1.0, 0.05);  // seed-to-seed sd 0.0013 over 10 seeds
  // the literal form sees the falling projected density of the window's ends
  EXPECT_GT(pi.pi_uncorrected, pi.pi);
  std::printf("[ measured ] Poisson N = 20000: PI = %.4f, uncorrected %.4f\n", pi.pi, pi.pi_uncorrected);
}

TEST(ProjectionIndex, ClusteredPatternIsClearlyAboveOne) {
  // Thomas-like: 200 parents, 50 children each uniform in a disc of radius 1% of the width
  std::mt19937_64 rng(9);
  const double l = 1e-3;
  std::uniform_real_distribution<double> u(0.0, l), angle(0.0, 2.0 * 3.14159265358979), unit(0.0, 1.0);
  std::vector<std::array<double, 2>> pts;
  for (int c = 0; c < 200; ++c) {
    const double px = u(rng), py = u(rng);
    for (int k = 0; k < 50; ++k) {
      const double rr = 0.01 * l * std::sqrt(unit(rng)), t = angle(rng);
      pts.push_back({std::clamp(px + rr * std::cos(t), 0.0, l), std::clamp(py + rr * std::sin(t), 0.0, l)});
    }
  }
  const ProjectionIndex pi = projection_index(pts, {0.0, 0.0}, {l, l});
  EXPECT_GT(pi.pi, 2.0);
  std::printf("[ measured ] clustered: PI = %.3f\n", pi.pi);
}

}  // namespace
