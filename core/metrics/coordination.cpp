// alpha = mean over measurement spheres (rm = hb/2) of the mean contact count inside (Section 3.3)
#include "core/metrics/coordination.hpp"

#include <cmath>
#include <numeric>

namespace ff::metrics {

Coordination coordination_number(const Particles& p, const PeriodicBox& box, const std::vector<int>& contacts,
                                 const Region& footprint, double rm, double z_centre) {
  Coordination out;
  const Vec3 l = footprint.length();
  const int nx = int(std::floor(l.x() / (2.0 * rm) + 1e-9)), ny = int(std::floor(l.y() / (2.0 * rm) + 1e-9));
  if (nx < 1 || ny < 1) return out;
  out.spheres = nx * ny;
  const double x0 = footprint.lo.x() + 0.5 * (l.x() - 2.0 * rm * nx) + rm;
  const double y0 = footprint.lo.y() + 0.5 * (l.y() - 2.0 * rm * ny) + rm;
  std::vector<double> sum(out.spheres, 0.0);
  std::vector<int> members(out.spheres, 0);
  // each particle lies in at most one sphere of the layer (they do not overlap): find the
  // nearest sphere centre on the grid and test it
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p.x[i];
    if (std::abs(x.z() - z_centre) >= rm) continue;
    const int ix = int(std::lround((x.x() - x0) / (2.0 * rm)));
    if (ix < 0 || ix >= nx) continue;
    // the sphere may hold the particle or one of its periodic images in y
    const double period = box.periodic[1] ? box.hi.y() - box.lo.y() : 0.0;
    int iy = -1;
    for (int shift = box.periodic[1] ? -1 : 0; shift <= (box.periodic[1] ? 1 : 0) && iy < 0; ++shift) {
      const double y = x.y() + shift * period;
      const int j = int(std::lround((y - y0) / (2.0 * rm)));
      if (j < 0 || j >= ny) continue;
      const Vec3 centre(x0 + 2.0 * rm * ix, y0 + 2.0 * rm * j, z_centre);
      if ((Vec3(x.x(), y, x.z()) - centre).squaredNorm() < rm * rm) iy = j;
    }
    if (iy < 0) continue;
    const int s = iy * nx + ix;
    sum[s] += contacts[i];
    ++members[s];
  }
  double total = 0.0;
  for (int s = 0; s < out.spheres; ++s)
    if (members[s] > 0) {
      total += sum[s] / members[s];
      ++out.spheres_used;
    }
  out.alpha = out.spheres_used ? total / out.spheres_used : 0.0;
  return out;
}

double mean_contact_count(const std::vector<int>& contacts) {
  if (contacts.empty()) return 0.0;
  return double(std::accumulate(contacts.begin(), contacts.end(), 0LL)) / double(contacts.size());
}

}  // namespace ff::metrics
