#include "core/cases/psd.hpp"

#include <cmath>
#include <stdexcept>

namespace ff::cases {

std::vector<double> sample_lognormal_diameters(double d50_volume, double sigma_ln, double d_min,
                                               double d_max, std::size_t count, std::mt19937_64& rng) {
  if (!(d_min > 0.0 && d_max > d_min)) throw std::invalid_argument("PSD: need 0 < d_min < d_max");
  const double mu = std::log(d50_volume) - 3.0 * sigma_ln * sigma_ln;
  std::normal_distribution<double> normal(mu, sigma_ln);
  std::vector<double> d;
  d.reserve(count);
  while (d.size() < count) {
    const double x = std::exp(normal(rng));
    if (x >= d_min && x <= d_max) d.push_back(x);
  }
  return d;
}

}  // namespace ff::cases
