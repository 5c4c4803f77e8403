// f(x | mu, sigma) = exp(-(ln x - mu)^2 / (2 sigma^2)) / (x sigma sqrt(2 pi)); Rbar_eq = exp(mu + sigma^2/2)   (Eq. 23, 24)
#include "core/metrics/lognormal.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ff::metrics {

LognormalFit fit_lognormal(const std::vector<double>& samples) {
  if (samples.size() < 2) throw std::invalid_argument("a log-normal fit needs at least 2 samples");
  LognormalFit f;
  f.count = int(samples.size());
  for (double x : samples) {
    if (!(x > 0.0)) throw std::invalid_argument("log-normal samples must be positive");
    f.mu += std::log(x);
  }
  f.mu /= f.count;
  double var = 0.0;
  for (double x : samples) var += (std::log(x) - f.mu) * (std::log(x) - f.mu);
  f.sigma = std::sqrt(var / f.count);
  f.mean = std::exp(f.mu + 0.5 * f.sigma * f.sigma);
  return f;
}

Histogram histogram(const std::vector<double>& samples, double w) {
  Histogram h;
  if (samples.empty() || !(w > 0.0)) return h;
  const double top = *std::max_element(samples.begin(), samples.end());
  const int bins = std::max(1, int(std::floor(top / w)) + 1);
  h.centre.resize(bins);
  h.fraction.assign(bins, 0.0);
  for (int k = 0; k < bins; ++k) h.centre[k] = (k + 0.5) * w;
  for (double x : samples) h.fraction[std::clamp(int(std::floor(x / w)), 0, bins - 1)] += 1.0;
  for (double& v : h.fraction) v /= double(samples.size());
  return h;
}

}  // namespace ff::metrics
