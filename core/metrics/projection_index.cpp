// PI = sum_{theta=0}^{179 deg} SCV_theta / 180, SCV = (sigma_v / mu_v)^2, x_theta = x cos + y sin   (Eq. 18-20)
#include "core/metrics/projection_index.hpp"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace ff::metrics {

namespace {
// Distribution function of S = U(0, la) + U(0, lb) (a trapezoid) at s.
double trapezoid_cdf(double s, double la, double lb) {
  const double p = std::min(la, lb), q = std::max(la, lb);
  if (s <= 0.0) return 0.0;
  if (s >= p + q) return 1.0;
  if (p <= 1e-12 * q) return s / q;  // a segment: uniform
  if (s < p) return s * s / (2.0 * p * q);
  if (s <= q) return (s - 0.5 * p) / q;
  const double t = p + q - s;
  return 1.0 - t * t / (2.0 * p * q);
}
}  // namespace

double spacing_scv(std::vector<double> c) {
  if (c.size() < 3) throw std::invalid_argument("spacing_scv needs at least 3 points");
  std::sort(c.begin(), c.end());
  const std::size_t m = c.size() - 1;
  double mean = 0.0;
  for (std::size_t k = 0; k < m; ++k) mean += c[k + 1] - c[k];
  mean /= double(m);
  double var = 0.0;
  for (std::size_t k = 0; k < m; ++k) var += (c[k + 1] - c[k] - mean) * (c[k + 1] - c[k] - mean);
  var /= double(m - 1);
  return mean > 0.0 ? var / (mean * mean) : std::nan("");
}

ProjectionIndex projection_index(const std::vector<std::array<double, 2>>& points,
                                 const std::array<double, 2>& lo, const std::array<double, 2>& hi) {
  ProjectionIndex out;
  out.count = int(points.size());
  if (points.size() < 3) throw std::invalid_argument("the projection index needs at least 3 points");
  const double wx = hi[0] - lo[0], wy = hi[1] - lo[1];
  std::vector<double> raw(points.size()), mapped(points.size());
  double sum = 0.0, sum_raw = 0.0;
  for (int deg = 0; deg < 180; ++deg) {
    const double th = deg * std::numbers::pi / 180.0, c = std::cos(th), s = std::sin(th);
    // projection of the window's lowest corner along this direction and the two lengths
    const double la = wx * std::abs(c), lb = wy * std::abs(s);
    const double s_min = (c >= 0.0 ? lo[0] : hi[0]) * c + (s >= 0.0 ? lo[1] : hi[1]) * s;
    for (std::size_t k = 0; k < points.size(); ++k) {
      raw[k] = points[k][0] * c + points[k][1] * s;
      mapped[k] = trapezoid_cdf(raw[k] - s_min, la, lb);
    }
    sum_raw += spacing_scv(raw);
    sum += spacing_scv(mapped);
  }
  out.pi = sum / 180.0;
  out.pi_uncorrected = sum_raw / 180.0;
  return out;
}

UniformExpectation uniform_pi_uncorrected(int n, const std::array<double, 2>& lo, const std::array<double, 2>& hi,
                                          int samples) {
  if (n < 3) throw std::invalid_argument("the projection index needs at least 3 points");
  if (samples < 2) throw std::invalid_argument("the uniform expectation needs at least 2 samples");
  // a fixed stream, and uniforms built from its raw 64-bit output (not the library's
  // distributions, whose algorithm the standard leaves open): the same value everywhere
  std::mt19937_64 rng(0x5eed'f1e7'0000'0001ULL + std::uint64_t(n));
  const auto uniform = [&rng](double a, double b) { return a + (b - a) * double(rng() >> 11) * 0x1.0p-53; };
  std::vector<std::array<double, 2>> points(n);
  double sum = 0.0, sum_sq = 0.0;
  for (int k = 0; k < samples; ++k) {
    for (auto& q : points) q = {uniform(lo[0], hi[0]), uniform(lo[1], hi[1])};
    const double v = projection_index(points, lo, hi).pi_uncorrected;
    sum += v;
    sum_sq += v * v;
  }
  UniformExpectation out;
  out.samples = samples;
  out.mean = sum / samples;
  out.sd = std::sqrt(std::max(0.0, (sum_sq - samples * out.mean * out.mean) / (samples - 1)));
  return out;
}

}  // namespace ff::metrics
