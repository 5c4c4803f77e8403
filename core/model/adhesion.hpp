#pragma once
#include "core/model/lanes.hpp"
#include "core/model/vec.hpp"

namespace ff::model {

// The vdW law acts out to zmax = Req / 4 (Section 2.2).
template <class R> FF_INLINE R vdw_range(R req) { return 0.25 * req; }

// Eq. 8 with the linear ramp below z0 (Figure 3): attractive magnitude at surface gap z;
// zero in overlap (z <= 0) and beyond zmax. R: double, or Lane4 for four pairs at once (both
// branches' operands are computed and one selected, lane by lane, as the scalar branches would
// round). The ramp A Req z / (6 z0^3) and the tail A Req / (6 z^2) share one division: the
// lanes compute both, and a division costs more than the products (vdW-only pairs are over half
// of a pile's).
template <class R>
FF_INLINE R vdw_force(R hamaker, R req, R z0, R gap) {
  const auto in_range = (gap > 0.0) & (gap <= vdw_range(req));
  const auto on_ramp = gap <= z0;
  const R numerator = hamaker * req * select(on_ramp, gap, constant<R>(1.0));
  const R denominator = select(on_ramp, 6.0 * z0 * z0 * z0, 6.0 * gap * gap);
  return select(in_range, numerator / denominator, constant<R>(0.0));
}
// Eq. 11, 21: depth of the well, E = A Req/(12 z0) + A Req/6 (1/z0 - 1/zmax).
FF_INLINE double vdw_well_depth(double hamaker, double req, double z0) {
  return hamaker * req / (12.0 * z0) + hamaker * req / 6.0 * (1.0 / z0 - 1.0 / vdw_range(req));
}

// Potential of the attraction, zero beyond zmax, -E_well at and below z = 0 (F = -dU/dz).
FF_INLINE double vdw_potential(double hamaker, double req, double z0, double gap) {
  const double zmax = vdw_range(req);
  if (gap >= zmax) return 0.0;
  if (gap <= 0.0) return -vdw_well_depth(hamaker, req, z0);
  const double tail_from = gap > z0 ? gap : z0;
  const double tail = hamaker * req / 6.0 * (1.0 / tail_from - 1.0 / zmax);
  if (gap >= z0) return -tail;
  const double ramp = hamaker * req / (12.0 * z0 * z0 * z0) * (z0 * z0 - gap * gap);
  return -(tail + ramp);
}

// Stiffness the timestep bound must cover: |dF/dz| just above z0 (twice the ramp's).
FF_INLINE double vdw_stiffness(double hamaker, double req, double z0) {
  return hamaker * req / (3.0 * z0 * z0 * z0);
}

}  // namespace ff::model
