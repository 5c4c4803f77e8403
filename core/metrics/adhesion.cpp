// adhered: gap <= zmax = R/4; critical radius bracket vs the inverse of Eq. 12
#include "core/metrics/adhesion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/metrics/particle_set.hpp"
#include "core/model/adhesion.hpp"

namespace ff::metrics {

std::vector<char> adhered_to(const Particles& p, const Wall& plate) {
  std::vector<char> out(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    double gap = 0.0;
    out[i] = wall_gap(plate, p.x[i], p.radius[i], gap) && gap <= model::vdw_range(p.radius[i]);
  }
  return out;
}

EscapeBracket escape_bracket(const std::vector<double>& radii, const std::vector<char>& adhered) {
  EscapeBracket b;
  const double nan = std::nan("");
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < radii.size(); ++i) {
    if (adhered[i]) lo = std::max(lo, radii[i]);
    else hi = std::min(hi, radii[i]);
  }
  b.largest_adhering = std::isfinite(lo) ? lo : nan;
  b.smallest_escaping = std::isfinite(hi) ? hi : nan;
  b.consistent = !(std::isfinite(lo) && std::isfinite(hi)) || lo < hi;
  b.critical = std::isfinite(lo) && std::isfinite(hi) ? 0.5 * (lo + hi) : nan;
  return b;
}

TapOff tap_off(const Particles& p, const std::vector<char>& adhered, const std::vector<double>& edges) {
  TapOff t;
  t.particles = int(p.size());
  t.largest_adhered_diameter = std::nan("");
  const int bins = std::max(0, int(edges.size()) - 1);
  t.adhered_count.assign(bins, 0.0);
  t.total_count.assign(bins, 0.0);
  for (int k = 0; k < bins; ++k) t.bin_centre.push_back(0.5 * (edges[k] + edges[k + 1]));
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = 2.0 * p.radius[i];
    if (adhered[i]) {
      ++t.adhered;
      if (!(t.largest_adhered_diameter >= d)) t.largest_adhered_diameter = d;
    }
    if (bins == 0) continue;
    // bin k holds [edges[k], edges[k+1]); the top edge belongs to the last bin
    int k = int(std::upper_bound(edges.begin(), edges.end(), d) - edges.begin()) - 1;
    if (d == edges.back()) k = bins - 1;
    if (k < 0 || k >= bins) continue;
    t.total_count[k] += 1.0;
    if (adhered[i]) t.adhered_count[k] += 1.0;
  }
  t.fraction = t.particles ? double(t.adhered) / t.particles : std::nan("");
  return t;
}

}  // namespace ff::metrics
