#pragma once
#include "core/model/vec.hpp"

namespace ff::model {

struct NormalForce {
  double elastic;  // kn * delta_n, what the friction and rolling limits use
  double total;    // elastic + dashpot; may be tensile near separation (PFC "full" dashpot)
};

// Eq. 1: kn = 2 Ec (Ra + Rb); a wall is a particle of the same radius, kn = 4 Ec R.
FF_INLINE double normal_stiffness(double modulus, double radius_a, double radius_b) {
  return 2.0 * modulus * (radius_a + radius_b);
}

// Eq. 2: Fn = kn delta_n + eta_n d(delta_n)/dt, compression positive.
FF_INLINE NormalForce linear_normal_force(double kn, double eta_n, double overlap,
                                       double overlap_rate) {
  const double elastic = kn * overlap;
  return {elastic, elastic + eta_n * overlap_rate};
}

}  // namespace ff::model
