#pragma once
#include "core/model/tangential.hpp"
#include "core/model/vec.hpp"

namespace ff::model {

template <class V>
struct RollingResultT {
  V moment;  // rolling moment on a (on b it is the opposite)
  MaskOf<V> slipping;
  Real<V> slip_dissipation;
};
using RollingResult = RollingResultT<Vec3>;

// Eq. 6 with PFC rrlinear: kr = ks Req^2.
template <class R> FF_INLINE R rolling_stiffness(R ks, std::type_identity_t<R> req) { return ks * req * req; }

// Eq. 6, 7: dMr = -kr w_r dt with w_r the tangential part of (wa - wb); |Mr| <= mu_r Req Fn_e.
// `moment` is the contact's history, updated in place. (Templates on V as in tangential.hpp.)
template <class V>
FF_INLINE RollingResultT<V> rolling_spring_slider(V& moment, const Same<V>& n, const Same<V>& w_relative,
                                                  Same<Real<V>> kr, Same<Real<V>> mu_r,
                                                  Same<Real<V>> req, Same<Real<V>> normal_load,
                                                  double dt) {
  using R = Real<V>;
  const V w_r = w_relative - n * n.dot(w_relative);
  const V trial = rotate_into_tangent_plane<V>(moment, n) - kr * dt * w_r;
  const CappedT<V> capped =
      cap_spring<V>(trial, mu_r * req * select(normal_load > 0.0, normal_load, constant<R>(0.0)), kr);
  moment = capped.value;
  return {moment, capped.capped, capped.dissipation};
}

}  // namespace ff::model
