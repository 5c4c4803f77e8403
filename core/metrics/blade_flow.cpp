// Solid fraction and mean vx by height in a window at the blade; the height where the flow
// turns from the bed's rest to the blade's speed.
#include "core/metrics/blade_flow.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/metrics/volume.hpp"

namespace ff::metrics {

SliceProfile slice_profile(const Particles& p, double x0, double x1, double width, double bed_z,
                           double slice, int slices) {
  constexpr double kUnbounded = std::numeric_limits<double>::infinity();
  SliceProfile out;
  std::vector<double> volume(slices, 0.0), momentum(slices, 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i];
    const Vec3& c = p.x[i];
    if (c.x() + r <= x0 || c.x() - r >= x1) continue;
    // The window spans the periodic width, so a sphere and its image across y add up to the
    // sphere's own part between the x planes: y stays unbounded.
    const int first = std::max(0, int(std::floor((c.z() - r - bed_z) / slice)));
    const int last = std::min(slices - 1, int(std::floor((c.z() + r - bed_z) / slice)));
    for (int k = first; k <= last; ++k) {
      const double v = sphere_box_volume(c, r, Vec3(x0, -kUnbounded, bed_z + k * slice),
                                         Vec3(x1, kUnbounded, bed_z + (k + 1) * slice));
      volume[k] += v;
      momentum[k] += v * p.v[i].x();
    }
  }
  const double slice_volume = (x1 - x0) * width * slice;
  for (int k = 0; k < slices; ++k) {
    out.height.push_back((k + 0.5) * slice);
    out.solid_fraction.push_back(volume[k] / slice_volume);
    out.mean_vx.push_back(volume[k] > 0.0 ? momentum[k] / volume[k] : std::nan(""));
  }
  return out;
}

double first_crossing(const std::vector<double>& height, const std::vector<double>& value, double level) {
  double below_h = std::nan(""), below_v = std::nan("");
  for (std::size_t k = 0; k < value.size(); ++k) {
    if (!std::isfinite(value[k])) continue;
    if (value[k] >= level) {
      if (!std::isfinite(below_v)) return height[k];  // already there in the lowest slice with solid
      return below_h + (level - below_v) / (value[k] - below_v) * (height[k] - below_h);
    }
    below_h = height[k];
    below_v = value[k];
  }
  return std::nan("");
}

double solid_height(const SliceProfile& profile, double slice, double top) {
  double h = 0.0;
  for (std::size_t k = 0; k < profile.height.size(); ++k) {
    const double lo = profile.height[k] - 0.5 * slice;
    h += profile.solid_fraction[k] * std::clamp(top - lo, 0.0, slice);
  }
  return h;
}

}  // namespace ff::metrics
