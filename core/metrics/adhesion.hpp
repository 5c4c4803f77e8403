#pragma once
#include <vector>

#include "core/world/particles.hpp"
#include "core/world/walls.hpp"

namespace ff::metrics {

// A particle adheres to the plate when its surface gap is within the vdW range zmax = R / 4
// (docs/study.md Case 3; the plate is a particle of infinite radius, Req = R).
std::vector<char> adhered_to(const Particles& p, const Wall& plate);

// Escape test: the bracket of the critical radius from (radius, adhered) results of every round:
// the largest adhering and the smallest escaping radius; `consistent` when every adhering
// radius lies below every escaping one. critical = the bracket's midpoint.
struct EscapeBracket {
  double largest_adhering = 0.0, smallest_escaping = 0.0;  // NaN when there is none
  double critical = 0.0;                                  // NaN unless both exist
  bool consistent = true;
};
EscapeBracket escape_bracket(const std::vector<double>& radii, const std::vector<char>& adhered);

// Tap-off: the adhering particles by diameter bin (edges ascending), the largest adhering
// diameter and the fraction (by count) that adheres.
struct TapOff {
  int particles = 0, adhered = 0;
  double fraction = 0.0;
  double largest_adhered_diameter = 0.0;  // NaN when none adheres
  std::vector<double> bin_centre, adhered_count, total_count;
};
TapOff tap_off(const Particles& p, const std::vector<char>& adhered, const std::vector<double>& diameter_edges);

}  // namespace ff::metrics
