// repose angle = atan(-slope of the top profile between 10% and 90% of H), and atan(2 H / D_base)
#include "core/metrics/repose.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace ff::metrics {

ReposeAngle repose_angle(const Particles& p, const Vec3& axis, double bed_z, double w, double fit_low,
                         double fit_high) {
  if (p.size() == 0) throw std::invalid_argument("no particles: the repose angle is undefined");
  ReposeAngle out;
  std::vector<double> r(p.size()), edge(p.size());
  double r_max = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    r[i] = std::hypot(p.x[i].x() - axis.x(), p.x[i].y() - axis.y());
    edge[i] = r[i] + p.radius[i];
    r_max = std::max(r_max, r[i]);
  }
  const int bins = int(std::floor(r_max / w)) + 1;
  std::vector<double> top(bins, -1.0);
  std::vector<int> bin_of(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    bin_of[i] = std::min(bins - 1, int(std::floor(r[i] / w)));
    top[bin_of[i]] = std::max(top[bin_of[i]], p.x[i].z() + p.radius[i] - bed_z);
  }
  // the heap ends at the first empty bin out from the first occupied one: particles beyond it
  // rolled away alone and are not its surface
  int first = 0;
  while (top[first] < 0.0) ++first;
  int foot = first;
  while (foot + 1 < bins && top[foot + 1] >= 0.0) ++foot;
  out.height = 0.0;
  for (int k = first; k <= foot; ++k) out.height = std::max(out.height, top[k]);
  double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
  for (int k = first; k <= foot; ++k) {
    const double x = (k + 0.5) * w;
    out.bin_centre.push_back(x);
    out.bin_top.push_back(top[k]);
    if (top[k] < fit_low * out.height || top[k] > fit_high * out.height) continue;
    ++out.fit_bins;
    sx += x; sy += top[k]; sxx += x * x; sxy += x * top[k];
  }
  const double n = out.fit_bins;
  const double det = n * sxx - sx * sx;
  out.angle_fit = out.fit_bins >= 2 && det > 0.0 ? std::atan(-(n * sxy - sx * sy) / det) : std::nan("");
  double base_radius = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (bin_of[i] <= foot) base_radius = std::max(base_radius, edge[i]);
  out.base_diameter = 2.0 * base_radius;
  out.angle_2h_d = std::atan(2.0 * out.height / out.base_diameter);
  return out;
}

double retained_fraction(const Particles& p, const Vec3& axis, double radius) {
  if (p.size() == 0) return std::nan("");
  std::size_t inside = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (std::hypot(p.x[i].x() - axis.x(), p.x[i].y() - axis.y()) < radius) ++inside;
  return double(inside) / double(p.size());
}

}  // namespace ff::metrics
