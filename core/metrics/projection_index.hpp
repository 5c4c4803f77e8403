#pragma once
#include <array>
#include <vector>

namespace ff::metrics {

// Projection index PI (Eq. 18-20) of points (x, y) in the window [x0, x1] x [y0, y1].
// For theta = 0..179 deg the points project to x cos(theta) + y sin(theta); SCV_theta = (std /
// mean)^2 of the adjacent spacings of the sorted coordinates (std with N - 1); PI = mean SCV.
// [choice] `pi` first maps each projected coordinate through the distribution function of the
// projection of a uniform point in the window (a trapezoid), so a Poisson pattern gives PI = 1 at
// every angle; the literal form (`pi_uncorrected`) is biased above 1 at oblique angles because
// the projected density of a rectangle falls to zero at its ends (docs/metrics.md).
struct ProjectionIndex {
  double pi = 0.0;
  double pi_uncorrected = 0.0;
  int count = 0;
};
// Needs at least 3 points (2 spacings); the caller reports fewer as undefined.
ProjectionIndex projection_index(const std::vector<std::array<double, 2>>& points,
                                 const std::array<double, 2>& lo, const std::array<double, 2>& hi);

// The literal PI (`pi_uncorrected`) of N points uniform in the same window: its mean and
// seed-to-seed standard deviation over `samples` patterns drawn from a fixed stream (so the
// value is reproducible). It grows with N (about ln N), so a rise of the literal PI with N
// alone is not clustering; a measured literal PI is read against this.
struct UniformExpectation {
  double mean = 0.0, sd = 0.0;
  int samples = 0;
};
UniformExpectation uniform_pi_uncorrected(int n, const std::array<double, 2>& lo, const std::array<double, 2>& hi,
                                          int samples = 64);

// SCV of the adjacent spacings of the (unsorted) 1-D coordinates (Eq. 19).
double spacing_scv(std::vector<double> coordinates);

}  // namespace ff::metrics
