#include "core/cases/packing.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace ff::cases {

std::vector<Vec3> insert_without_overlap(const std::vector<double>& radii, const Vec3& lo,
                                         const Vec3& hi, const PeriodicBox& box,
                                         std::mt19937_64& rng, int max_attempts,
                                         const Placement& place) {
  if (radii.empty()) return {};
  const double r_max = *std::max_element(radii.begin(), radii.end());
  const double cell = 2.0 * r_max;
  std::array<int, 3> n{};
  for (int k = 0; k < 3; ++k) n[k] = std::max(1, int(std::floor((hi[k] - lo[k]) / cell)));
  auto cell_of = [&](const Vec3& x) {
    std::array<int, 3> c{};
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(int(std::floor((x[k] - lo[k]) / (hi[k] - lo[k]) * n[k])), 0, n[k] - 1);
    return c;
  };
  auto key = [&](const std::array<int, 3>& c) { return (std::int64_t(c[2]) * n[1] + c[1]) * n[0] + c[0]; };
  std::unordered_map<std::int64_t, std::vector<int>> grid;

  std::vector<int> order(radii.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return radii[a] > radii[b]; });
  std::vector<Vec3> x(radii.size(), Vec3::Zero());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i : order) {
    const double r = radii[i];
    bool placed = false;
    for (int attempt = 0; attempt < max_attempts && !placed; ++attempt) {
      Vec3 p;
      for (int k = 0; k < 3; ++k) {
        const bool wrap = box.periodic[k];
        const double a = wrap ? lo[k] : lo[k] + r, b = wrap ? hi[k] : hi[k] - r;
        if (b < a) throw std::invalid_argument("insertion region is thinner than a particle along axis " + std::to_string(k));
        p[k] = a + (b - a) * unit(rng);
      }
      if (place && !place(p, r)) continue;
      const auto c = cell_of(p);
      bool free = true;
      for (int dz = -1; dz <= 1 && free; ++dz)
        for (int dy = -1; dy <= 1 && free; ++dy)
          for (int dx = -1; dx <= 1 && free; ++dx) {
            std::array<int, 3> m{c[0] + dx, c[1] + dy, c[2] + dz};
            bool skip = false;
            for (int k = 0; k < 3; ++k) {
              if (m[k] < 0 || m[k] >= n[k]) {
                if (!box.periodic[k]) { skip = true; break; }
                m[k] = (m[k] + n[k]) % n[k];
              }
            }
            if (skip) continue;
            const auto it = grid.find(key(m));
            if (it == grid.end()) continue;
            for (int j : it->second)
              if (box.minimum_image(x[j] - p).norm() < r + radii[j]) { free = false; break; }
          }
      if (free) {
        x[i] = p;
        grid[key(c)].push_back(i);
        placed = true;
      }
    }
    if (!placed)
      throw std::runtime_error("random insertion: no free place for particle " + std::to_string(i) +
                               " after " + std::to_string(max_attempts) +
                               " tries; enlarge the region (lower the solid fraction)");
  }
  return x;
}

}  // namespace ff::cases
