#pragma once
#include "core/metrics/particle_set.hpp"

namespace ff::metrics {

// Surface roughness xi (Eq. 15, 16) and coverage: nx x ny vertical rays at the cell centres of
// the footprint, nx = max(1, round(2 lb / d50)), ny = max(1, round(2 wb / d50)) (nearest
// integer); h_i = elevation above the bed (bed_z) of the first hit from above, i.e. the top of the
// highest sphere the ray meets (every particle counts, whatever its height), 0 on the bare bed;
// xi = sample standard deviation of h (N - 1) / d50; coverage = fraction of rays that hit.
struct Roughness {
  double xi = 0.0;
  double coverage = 0.0;
  double mean_elevation = 0.0;  // m: hbar, the mean top (metric top_mean)
  int nx = 0, ny = 0;
};
Roughness surface_roughness(const Particles& p, const PeriodicBox& box, const Region& footprint,
                            double bed_z, double d50);

}  // namespace ff::metrics
