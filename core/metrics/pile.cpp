// lambda = N_coarse / N_fine; co-moving fraction = #(vx > threshold V) / N_pile
#include "core/metrics/pile.hpp"

#include <cmath>

namespace ff::metrics {

PileComposition pile_composition(const Particles& p, const std::vector<char>& in_pile, double comoving_speed) {
  PileComposition c;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!in_pile[i]) continue;
    ++c.particles;
    (p.species[i] == 1 ? c.fine : c.coarse) += 1;
    c.comoving += p.v[i].x() > comoving_speed;
  }
  c.lambda = c.fine > 0 ? double(c.coarse) / c.fine : std::nan("");
  c.comoving_fraction = c.particles > 0 ? double(c.comoving) / c.particles : std::nan("");
  return c;
}

}  // namespace ff::metrics
