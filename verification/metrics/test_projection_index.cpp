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

TEST(ProjectionIndex, UniformExpectationMatchesIndependentUniformPatterns) {
  // the literal PI of N uniform points in a 4 x 1.4 window, averaged over 100 patterns of an
  // independent stream, against the function's 64-pattern expectation: within 4 standard errors
  // of the difference; it rises with N (the finite-window effect), while the corrected PI of
  // the same patterns stays at 1
  const std::array<double, 2> lo{0.0, 0.0}, hi{4e-3, 1.4e-3};
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> ux(lo[0], hi[0]), uy(lo[1], hi[1]);
  double previous = 0.0;
  for (const int n : {50, 300}) {
    const UniformExpectation e = uniform_pi_uncorrected(n, lo, hi);
    EXPECT_EQ(e.samples, 64);
    const int m = 100;
    double sum = 0.0, sum_sq = 0.0, corrected = 0.0;
    std::vector<std::array<double, 2>> pts(n);
    for (int k = 0; k < m; ++k) {
      for (auto& q : pts) q = {ux(rng), uy(rng)};
      const ProjectionIndex pi = projection_index(pts, lo, hi);
      sum += pi.pi_uncorrected;
      sum_sq += pi.pi_uncorrected * pi.pi_uncorrected;
      corrected += pi.pi;
    }
    const double mean = sum / m, sd = std::sqrt((sum_sq - m * mean * mean) / (m - 1));
    const double se = std::sqrt(sd * sd / m + e.sd * e.sd / e.samples);
    EXPECT_NEAR(e.mean, mean, 4.0 * se) << n;
    EXPECT_NEAR(e.sd, sd, 0.35 * sd) << n;  // 64 samples: the sd's own relative error is ~9%
    EXPECT_NEAR(corrected / m, 1.0, 0.05) << n;
    EXPECT_GT(e.mean, previous + 0.05) << "the literal PI of a uniform pattern grows with N";
    previous = e.mean;
    // reproducible: the same stream gives the same value
    EXPECT_EQ(uniform_pi_uncorrected(n, lo, hi).mean, e.mean);
    std::printf("[ measured ] uniform N = %d: literal PI %.4f (sd %.4f) vs independent %.4f (sd %.4f); corrected %.4f\n",
                n, e.mean, e.sd, mean, sd, corrected / m);
  }
  EXPECT_THROW(uniform_pi_uncorrected(2, lo, hi), std::invalid_argument);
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
