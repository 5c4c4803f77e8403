// Eq. 23, 24: the maximum-likelihood log-normal fit recovers mu and sigma of synthetic samples.
#include <gtest/gtest.h>

#include <random>

#include "core/metrics/lognormal.hpp"

namespace {

using namespace ff::metrics;

TEST(Lognormal, ExactOnTwoSamples) {
  const LognormalFit f = fit_lognormal({std::exp(1.0), std::exp(3.0)});
  EXPECT_NEAR(f.mu, 2.0, 1e-14);
  EXPECT_NEAR(f.sigma, 1.0, 1e-14);  // ML: divisor n
  EXPECT_NEAR(f.mean, std::exp(2.5), 1e-12);
  EXPECT_THROW(fit_lognormal({1.0}), std::invalid_argument);
  EXPECT_THROW(fit_lognormal({1.0, -1.0}), std::invalid_argument);
}

TEST(Lognormal, RecoversSyntheticParameters) {
  const double mu = std::log(15e-6), sigma = 0.35;
  const int n = 200000;
  std::mt19937_64 rng(5);
  std::lognormal_distribution<double> d(mu, sigma);
  std::vector<double> x(n);
  for (double& v : x) v = d(rng);
  const LognormalFit f = fit_lognormal(x);
  // standard errors sigma/sqrt(n) = 7.8e-4 and sigma/sqrt(2n) = 5.5e-4: 5 of them
  EXPECT_NEAR(f.mu, mu, 5 * sigma / std::sqrt(n));
  EXPECT_NEAR(f.sigma, sigma, 5 * sigma / std::sqrt(2.0 * n));
  EXPECT_NEAR(f.mean / std::exp(mu + sigma * sigma / 2), 1.0, 5e-3);
}

TEST(Lognormal, HistogramFractions) {
  const Histogram h = histogram({0.5e-6, 1.5e-6, 1.7e-6, 3.2e-6}, 1e-6);
  ASSERT_EQ(h.centre.size(), 4u);
  EXPECT_DOUBLE_EQ(h.centre[1], 1.5e-6);
  EXPECT_DOUBLE_EQ(h.fraction[0], 0.25);
  EXPECT_DOUBLE_EQ(h.fraction[1], 0.5);
  EXPECT_DOUBLE_EQ(h.fraction[2], 0.0);
  EXPECT_DOUBLE_EQ(h.fraction[3], 0.25);
}

}  // namespace
