#pragma once
#include <cmath>

#include "core/model/vec.hpp"

namespace ff::model {

struct TangentialResult {
  Vec3 force;               // shear force on b: spring plus dashpot (dashpot off while sliding)
  bool sliding;
  double slip_dissipation;  // energy dissipated by the Coulomb cap this step
};

// Keeps an incremental spring or moment in the current tangent plane with its magnitude:
// a rotation of the contact rotates the stored state instead of shrinking it.
FF_INLINE Vec3 rotate_into_tangent_plane(const Vec3& stored, const Vec3& n) {
  const double before = stored.squaredNorm();
  if (before == 0.0) return stored;
  const double normal_part = n.dot(stored);
  const Vec3 projected = stored - n * normal_part;
  const double x = normal_part * normal_part;  // before - after
  // The normal turns little per step: then sqrt(before/after) = 1 + x/(2 before) + O(x^2/before^2)
  // to below rounding, without the root.
  if (x < 1e-8 * before) return projected * (1.0 + 0.5 * x / before);
  const double after = projected.squaredNorm();
  if (after == 0.0) return Vec3::Zero();
  return projected * std::sqrt(before / after);
}

// Eq. 2, 3: incremental shear spring dFs = -ks v_t dt with the Coulomb cap |Fs| <= mu Fn_e;
// the shear dashpot -eta_s v_t acts only while sticking (PFC convention).
// `spring` is the contact's history, updated in place.
FF_INLINE TangentialResult incremental_coulomb(Vec3& spring, const Vec3& n, const Vec3& v_t,
                                            double ks, double eta_s, double mu,
                                            double normal_load, double dt) {
  const Vec3 trial = rotate_into_tangent_plane(spring, n) - ks * dt * v_t;
  const double limit = mu * (normal_load > 0.0 ? normal_load : 0.0);
  const double squared = trial.squaredNorm();  // compared squared: no root to decide
  // Both outcomes are computed and one selected, without a branch: in a bed about a quarter of
  // the contacts slide, in an order no branch predictor learns, and each miss flushes the
  // overlapped work of the next contacts.
  const bool sliding = squared > limit * limit;
  const double scale = select(sliding, limit / std::sqrt(squared), 1.0);
  spring = trial * scale;
  const Vec3 force = spring - select(sliding, 0.0, eta_s) * v_t;
  return {force, sliding, select(sliding, (trial - spring).dot(spring) / ks, 0.0)};
}

}  // namespace ff::model
