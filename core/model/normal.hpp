#pragma once
#include <type_traits>

#include "core/model/vec.hpp"

namespace ff::model {

template <class R>
struct NormalForceT {
  R elastic;  // kn * delta_n, what the friction and rolling limits use
  R total;    // elastic + dashpot; may be tensile near separation (PFC "full" dashpot)
};
using NormalForce = NormalForceT<double>;

// Eq. 1: kn = 2 Ec (Ra + Rb); a wall is a particle of the same radius, kn = 4 Ec R.
FF_INLINE double normal_stiffness(double modulus, double radius_a, double radius_b) {
  return 2.0 * modulus * (radius_a + radius_b);
}

// Eq. 2: Fn = kn delta_n + eta_n d(delta_n)/dt, compression positive. R: double, or Lane4 for
// four contacts at once (lanes.hpp).
template <class R>
FF_INLINE NormalForceT<R> linear_normal_force(R kn, std::type_identity_t<R> eta_n,
                                              std::type_identity_t<R> overlap,
                                              std::type_identity_t<R> overlap_rate) {
  const R elastic = kn * overlap;
  return {elastic, elastic + eta_n * overlap_rate};
}

}  // namespace ff::model
