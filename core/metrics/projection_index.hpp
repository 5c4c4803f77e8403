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

// SCV of the adjacent spacings of the (unsorted) 1-D coordinates (Eq. 19).
double spacing_scv(std::vector<double> coordinates);

}  // namespace ff::metrics
