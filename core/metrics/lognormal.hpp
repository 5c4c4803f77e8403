#pragma once
#include <vector>

namespace ff::metrics {

// Log-normal maximum-likelihood fit (Eq. 23): mu = mean of ln x, sigma^2 = mean of
// (ln x - mu)^2 (the ML estimate, divisor n); Rbar_eq = exp(mu + sigma^2 / 2) (Eq. 24).
struct LognormalFit {
  double mu = 0.0, sigma = 0.0, mean = 0.0;
  int count = 0;
};
// Needs at least 2 positive samples (throws otherwise; the caller reports it as undefined).
LognormalFit fit_lognormal(const std::vector<double>& samples);

// Histogram with bins [k w, (k+1) w) from 0 to the largest sample: bin centres and the fraction
// of the samples in each bin.
struct Histogram {
  std::vector<double> centre, fraction;
};
Histogram histogram(const std::vector<double>& samples, double bin_width);

}  // namespace ff::metrics
