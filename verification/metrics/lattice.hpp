#pragma once
// Test helpers: lattices of spheres as a particle set.
#include <cmath>
#include <numbers>
#include <vector>

#include "core/world/particles.hpp"

namespace fftest {

inline void add_sphere(ff::Particles& p, const ff::Vec3& x, double r, int species = 0,
                       const ff::Vec3& v = ff::Vec3::Zero()) {
  p.add(std::int64_t(p.size()), species, r, 5500.0, x, v, ff::Vec3::Zero());
}

// Lattice points basis + spacing * (i, j, k) with every point inside [lo, hi).
inline ff::Particles lattice(const std::vector<ff::Vec3>& basis, double spacing, double radius,
                             const ff::Vec3& lo, const ff::Vec3& hi) {
  ff::Particles p;
  const int i0 = int(std::floor(lo.x() / spacing)) - 1, i1 = int(std::ceil(hi.x() / spacing)) + 1;
  const int j0 = int(std::floor(lo.y() / spacing)) - 1, j1 = int(std::ceil(hi.y() / spacing)) + 1;
  const int k0 = int(std::floor(lo.z() / spacing)) - 1, k1 = int(std::ceil(hi.z() / spacing)) + 1;
  for (int k = k0; k <= k1; ++k)
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i)
        for (const ff::Vec3& b : basis) {
          const ff::Vec3 x = (ff::Vec3(i, j, k) + b) * spacing;
          if ((x.array() >= lo.array()).all() && (x.array() < hi.array()).all()) add_sphere(p, x, radius);
        }
  return p;
}

inline std::vector<ff::Vec3> simple_cubic() { return {ff::Vec3(0.5, 0.5, 0.5)}; }
inline std::vector<ff::Vec3> face_centred_cubic() {
  return {ff::Vec3(0.25, 0.25, 0.25), ff::Vec3(0.75, 0.75, 0.25), ff::Vec3(0.75, 0.25, 0.75),
          ff::Vec3(0.25, 0.75, 0.75)};
}

}  // namespace fftest
