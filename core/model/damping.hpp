#pragma once
#include "core/model/vec.hpp"
#include <cmath>
#include <numbers>

namespace ff::model {

// Eq. 5: damping ratio from the coefficient of restitution, beta = -ln e / sqrt(ln^2 e + pi^2).
FF_INLINE double damping_ratio(double restitution) {
  const double l = std::log(restitution);
  return -l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

// Eq. 4: dashpot coefficient eta = 2 beta sqrt(m k).
FF_INLINE double dashpot_coefficient(double beta, double mass, double stiffness) {
  return 2.0 * beta * std::sqrt(mass * stiffness);
}

}  // namespace ff::model
