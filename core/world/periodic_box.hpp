#pragma once
#include <array>
#include <cmath>

#include "core/model/vec.hpp"

namespace ff {

// The domain. Periodic axes wrap with period hi - lo and use the minimum image; the others
// are bounded by walls, lo/hi there only describe the region of interest.
struct PeriodicBox {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
  std::array<bool, 3> periodic{false, false, false};

  Vec3 length() const { return hi - lo; }

  // Shortest separation vector under the periodic axes.
  Vec3 minimum_image(Vec3 d) const {
    for (int k = 0; k < 3; ++k)
      if (periodic[k]) {
        const double l = hi[k] - lo[k];
        d[k] -= l * std::nearbyint(d[k] / l);
      }
    return d;
  }

  // Maps a position into [lo, hi) along the periodic axes.
  Vec3 wrap(Vec3 x) const {
    for (int k = 0; k < 3; ++k)
      if (periodic[k]) {
        const double l = hi[k] - lo[k];
        x[k] -= l * std::floor((x[k] - lo[k]) / l);
        if (x[k] >= hi[k]) x[k] -= l;  // rounding at the upper edge
      }
    return x;
  }
};

}  // namespace ff
