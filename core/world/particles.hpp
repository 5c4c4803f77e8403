#pragma once
#include <cstdint>
#include <numbers>
#include <vector>

#include "core/model/vec.hpp"
#include "core/model/sphere.hpp"

namespace ff {

// Particle store, structure of arrays. Spheres: inertia 2/5 m R^2. The engine may reorder
// particles (space-filling curve); `id` is the stable identity used in every output.
struct Particles {
  std::vector<std::int64_t> id;
  std::vector<int> species;
  std::vector<double> radius, mass, inv_mass, inv_inertia;
  std::vector<Vec3> x, v, w, f, t;

  std::size_t size() const { return radius.size(); }

  void add(std::int64_t pid, int species_index, double r, double density, const Vec3& position,
           const Vec3& velocity, const Vec3& angular_velocity) {
    const double m = model::sphere_volume(r) * density;
    id.push_back(pid);
    species.push_back(species_index);
    radius.push_back(r);
    mass.push_back(m);
    inv_mass.push_back(1.0 / m);
    inv_inertia.push_back(1.0 / (0.4 * m * r * r));
    x.push_back(position);
    v.push_back(velocity);
    w.push_back(angular_velocity);
    f.push_back(Vec3::Zero());
    t.push_back(Vec3::Zero());
  }

  // Reorders every column: new index k holds old index order[k].
  void permute(const std::vector<int>& order) {
    auto apply = [&](auto& column) {
      auto copy = column;
      for (std::size_t k = 0; k < order.size(); ++k) column[k] = copy[order[k]];
    };
    apply(id); apply(species); apply(radius); apply(mass); apply(inv_mass); apply(inv_inertia);
    apply(x); apply(v); apply(w); apply(f); apply(t);
  }
};

}  // namespace ff
