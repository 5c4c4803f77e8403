#pragma once
#include "core/model/tangential.hpp"
#include "core/model/vec.hpp"

namespace ff::model {

struct RollingResult {
  Vec3 moment;  // rolling moment on a (on b it is the opposite)
  bool slipping;
  double slip_dissipation;
};

// Eq. 6 with PFC rrlinear: kr = ks Req^2.
FF_INLINE double rolling_stiffness(double ks, double req) { return ks * req * req; }

// Eq. 6, 7: dMr = -kr w_r dt with w_r the tangential part of (wa - wb); |Mr| <= mu_r Req Fn_e.
// `moment` is the contact's history, updated in place.
FF_INLINE RollingResult rolling_spring_slider(Vec3& moment, const Vec3& n, const Vec3& w_relative,
                                           double kr, double mu_r, double req,
                                           double normal_load, double dt) {
  const Vec3 w_r = w_relative - n * n.dot(w_relative);
  const Vec3 trial = rotate_into_tangent_plane(moment, n) - kr * dt * w_r;
  const double limit = mu_r * req * (normal_load > 0.0 ? normal_load : 0.0);
  const double squared = trial.squaredNorm();
  const bool slipping = squared > limit * limit;  // selected without a branch, as the shear cap
  moment = trial * select(slipping, limit / std::sqrt(squared), 1.0);
  return {moment, slipping, select(slipping, (trial - moment).dot(moment) / kr, 0.0)};
}

}  // namespace ff::model
