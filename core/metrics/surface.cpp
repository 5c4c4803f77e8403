// xi = sqrt(sum (h_i - hbar)^2 / (N - 1)) / d50 with nx = 2 lb / d50, ny = 2 wb / d50   (Eq. 15, 16)
#include "core/metrics/surface.hpp"

#include <algorithm>
#include <cmath>

namespace ff::metrics {

Roughness surface_roughness(const Particles& p, const PeriodicBox& box, const Region& footprint,
                            double bed_z, double d50) {
  Roughness out;
  const Vec3 l = footprint.length();
  out.nx = std::max(1, int(std::lround(2.0 * l.x() / d50)));
  out.ny = std::max(1, int(std::lround(2.0 * l.y() / d50)));
  // A 2-D grid of the particles (and their periodic images in y) that can reach the footprint.
  double r_max = 0.0;
  for (double r : p.radius) r_max = std::max(r_max, r);
  const double cell = std::max(2.0 * r_max, 1e-300);
  const double gx0 = footprint.lo.x() - r_max, gy0 = footprint.lo.y() - r_max;
  const int cx = std::max(1, int(std::ceil((l.x() + 2.0 * r_max) / cell)));
  const int cy = std::max(1, int(std::ceil((l.y() + 2.0 * r_max) / cell)));
  std::vector<std::vector<Vec3>> cells(std::size_t(cx) * cy);  // centres per cell
  std::vector<std::vector<double>> radii(cells.size());
  const double period = box.periodic[1] ? box.hi.y() - box.lo.y() : 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int shift = box.periodic[1] ? -1 : 0; shift <= (box.periodic[1] ? 1 : 0); ++shift) {
      const Vec3 x = p.x[i] + Vec3(0.0, shift * period, 0.0);
      const int ix = int(std::floor((x.x() - gx0) / cell)), iy = int(std::floor((x.y() - gy0) / cell));
      if (ix < 0 || ix >= cx || iy < 0 || iy >= cy) continue;
      cells[std::size_t(iy) * cx + ix].push_back(x);
      radii[std::size_t(iy) * cx + ix].push_back(p.radius[i]);
    }
  const int n = out.nx * out.ny;
  double sum = 0.0, sum_sq = 0.0;
  int hits = 0;
  std::vector<double> h(n, 0.0);
  for (int j = 0; j < out.ny; ++j)
    for (int i = 0; i < out.nx; ++i) {
      const double X = footprint.lo.x() + (i + 0.5) * l.x() / out.nx;
      const double Y = footprint.lo.y() + (j + 0.5) * l.y() / out.ny;
      const int ix = int(std::floor((X - gx0) / cell)), iy = int(std::floor((Y - gy0) / cell));
      double top = -1.0;
      bool hit = false;
      for (int a = std::max(0, ix - 1); a <= std::min(cx - 1, ix + 1); ++a)
        for (int b = std::max(0, iy - 1); b <= std::min(cy - 1, iy + 1); ++b) {
          const std::size_t c = std::size_t(b) * cx + a;
          for (std::size_t k = 0; k < cells[c].size(); ++k) {
            const Vec3& x = cells[c][k];
            const double r = radii[c][k];
            const double rr = (X - x.x()) * (X - x.x()) + (Y - x.y()) * (Y - x.y());
            if (rr > r * r) continue;
            const double z = x.z() + std::sqrt(r * r - rr) - bed_z;
            if (!hit || z > top) top = z;
            hit = true;
          }
        }
      const double e = hit ? top : 0.0;
      h[j * out.nx + i] = e;
      hits += hit;
      sum += e;
    }
  out.mean_elevation = sum / n;
  for (double e : h) sum_sq += (e - out.mean_elevation) * (e - out.mean_elevation);
  out.xi = n > 1 ? std::sqrt(sum_sq / (n - 1)) / d50 : std::nan("");  // one ray: no spread
  out.coverage = double(hits) / n;
  return out;
}

}  // namespace ff::metrics
