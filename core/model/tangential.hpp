#pragma once
#include <type_traits>

#include "core/model/lanes.hpp"
#include "core/model/vec.hpp"

namespace ff::model {

// The laws are templates on the vector type V: Vec3 (one contact) or LaneVec3 (four, see
// lanes.hpp); Real<V> is its scalar (double or Lane4) and MaskOf<V> the type of a comparison
// (bool or Mask4).
// Arguments after the first that fixes V are not deduced, so Eigen expressions convert to Vec3.
template <class V> using Real = typename V::Scalar;
template <class V> using Same = std::type_identity_t<V>;
template <class V> using MaskOf = decltype(Real<V>() > Real<V>());

template <class V>
struct TangentialResultT {
  V force;               // shear force on b: spring plus dashpot (dashpot off while sliding)
  MaskOf<V> sliding;
  Real<V> slip_dissipation;  // energy dissipated by the Coulomb cap this step
};
using TangentialResult = TangentialResultT<Vec3>;

// Keeps an incremental spring or moment in the current tangent plane with its magnitude:
// a rotation of the contact rotates the stored state instead of shrinking it.
template <class V>
FF_INLINE V rotate_into_tangent_plane(const V& stored, const Same<V>& n) {
  using R = Real<V>;
  const R before = stored.squaredNorm();
  const R normal_part = n.dot(stored);
  const V projected = stored - n * normal_part;
  const R x = normal_part * normal_part;  // before - after
  // The normal turns little per step: then sqrt(before/after) = 1 + x/(2 before) + O(x^2/before^2)
  // to below rounding, without the root. (Nothing stored: returned as it is.)
  const auto small_turn = x < 1e-8 * before;
  V rotated = projected * (1.0 + 0.5 * x / before);
  if (any(!small_turn)) {  // rare: the root, and a spring turned fully into the normal drops
    const R after = projected.squaredNorm();
    const V rescaled = select(after == 0.0, V::Zero(), projected * sqrt_of(before / after));
    rotated = select(small_turn, rotated, rescaled);
  }
  return select(before == 0.0, stored, rotated);
}

// The cap both incremental springs share (Eq. 3 for the shear force, Eq. 7 for the rolling
// moment): the trial state, scaled back to |limit| when it is beyond it, and the energy the cap
// dissipates (its work against the state's stiffness). Compared squared, so no root decides.
// Both outcomes are computed and one selected, without a branch: in a bed about a quarter of the
// contacts slide, in an order no branch predictor learns, and each miss flushes the overlapped
// work of the next contacts.
template <class V>
struct CappedT {
  V value;
  MaskOf<V> capped;
  Real<V> dissipation;
};
template <class V>
FF_INLINE CappedT<V> cap_spring(const V& trial, Same<Real<V>> limit, Same<Real<V>> stiffness) {
  using R = Real<V>;
  const R squared = trial.squaredNorm();
  const auto capped = squared > limit * limit;
  const V value = trial * select(capped, limit / sqrt_of(squared), constant<R>(1.0));
  return {value, capped, select(capped, (trial - value).dot(value) / stiffness, constant<R>(0.0))};
}

// Eq. 2, 3: incremental shear spring dFs = -ks v_t dt with the Coulomb cap |Fs| <= mu Fn_e;
// the shear dashpot -eta_s v_t acts only while sticking (PFC convention).
// `spring` is the contact's history, updated in place.
template <class V>
FF_INLINE TangentialResultT<V> incremental_coulomb(V& spring, const Same<V>& n, const Same<V>& v_t,
                                                   Same<Real<V>> ks, Same<Real<V>> eta_s,
                                                   Same<Real<V>> mu, Same<Real<V>> normal_load,
                                                   double dt) {
  using R = Real<V>;
  const R zero = constant<R>(0.0);
  const V trial = rotate_into_tangent_plane<V>(spring, n) - ks * dt * v_t;
  const CappedT<V> capped = cap_spring<V>(trial, mu * select(normal_load > 0.0, normal_load, zero), ks);
  spring = capped.value;
  const V force = spring - select(capped.capped, zero, eta_s) * v_t;
  return {force, capped.capped, capped.dissipation};
}

}  // namespace ff::model
