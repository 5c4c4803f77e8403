#pragma once
#include <vector>

#include "core/world/particles.hpp"

namespace ff::metrics {

// lambda = N_coarse / N_fine of the pile (Figure 14e; species 0 coarse, 1 fine), and the
// co-moving fraction: pile particles with vx > threshold * V (docs/study.md, "Metrics": the flowability transition).
struct PileComposition {
  int particles = 0, coarse = 0, fine = 0, comoving = 0;
  double lambda = 0.0;             // NaN without fines
  double comoving_fraction = 0.0;  // NaN for an empty pile
};
PileComposition pile_composition(const Particles& p, const std::vector<char>& in_pile, double comoving_speed);

}  // namespace ff::metrics
