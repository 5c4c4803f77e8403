#pragma once
#include <random>
#include <vector>

namespace ff::cases {

// Diameters from a volume-based log-normal (median d50, sigma_ln) truncated to [dmin, dmax]:
// a number-based log-normal with median d50 exp(-3 sigma^2) (Hatch-Choate) has that volume
// distribution. Rejection keeps the truncation exact. Deterministic for a given generator.
std::vector<double> sample_lognormal_diameters(double d50_volume, double sigma_ln, double d_min,
                                               double d_max, std::size_t count, std::mt19937_64& rng);

}  // namespace ff::cases
