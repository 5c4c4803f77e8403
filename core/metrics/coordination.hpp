#pragma once
#include <vector>

#include "core/metrics/particle_set.hpp"

namespace ff::metrics {

// Coordination number alpha (Section 3.3): measurement spheres of radius rm = hb/2 tile the
// sampling region's footprint in one layer at height z_centre (= bed + rm): a square grid of
// touching spheres, floor(l / 2rm) per axis, the grid centred in the footprint. Per sphere, the
// mean contact count of the particles whose centres lie inside it; alpha is the mean over the
// spheres that hold at least one particle.
struct Coordination {
  double alpha = 0.0;
  int spheres = 0;       // spheres in the layer
  int spheres_used = 0;  // of them holding at least one particle
};
Coordination coordination_number(const Particles& p, const PeriodicBox& box, const std::vector<int>& contacts,
                                 const Region& footprint, double sphere_radius, double z_centre);

// Mean contact count over all particles (scene cases).
double mean_contact_count(const std::vector<int>& contacts);

}  // namespace ff::metrics
