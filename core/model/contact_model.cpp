#include "core/model/contact_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace ff::model {

MixedMaterial mix(const Material& a, const Material& b, Profile profile) {
  if (profile == Profile::yade_viscel) {
    const double e = 2.0 * a.restitution * b.restitution / (a.restitution + b.restitution);
    MixedMaterial m{a.modulus, clipped_damping_ratio(e), 0.5 * (a.stiffness_ratio + b.stiffness_ratio),
                    std::min(a.friction, b.friction), 0.0, 0.0, 0.5 * (a.z0 + b.z0), 0.0, 0.0};
    m.shear_per_normal = 1.0 / m.stiffness_ratio;
    m.shear_damping = 0.0;  // YADE's young/en mode: cs = 0
    m.modulus_b = b.modulus;
    m.profile = profile;
    return m;
  }
  const double e = 0.5 * (a.restitution + b.restitution);
  MixedMaterial m{
      2.0 * a.modulus * b.modulus / (a.modulus + b.modulus),
      damping_ratio(e),
      0.5 * (a.stiffness_ratio + b.stiffness_ratio),
      0.5 * (a.friction + b.friction),
      0.5 * (a.rolling_friction + b.rolling_friction),
      std::sqrt(a.hamaker * b.hamaker),
      0.5 * (a.z0 + b.z0),
      0.0,
      0.0,
  };
  m.shear_per_normal = 1.0 / m.stiffness_ratio;
  m.shear_damping = std::sqrt(m.shear_per_normal);
  return m;
}

double clipped_restitution(double beta) {
  const double w = std::sqrt(1.0 - beta * beta);
  return std::exp(-beta / w * (std::numbers::pi - std::atan2(2.0 * beta * w, 1.0 - 2.0 * beta * beta)));
}

double clipped_damping_ratio(double restitution) {
  if (!(restitution > 0.0 && restitution <= 1.0))
    throw std::invalid_argument("restitution must be in (0, 1]");
  if (restitution == 1.0) return 0.0;
  double lo = 0.0, hi = 1.0 - 1e-12;  // e falls monotonically from 1 at beta = 0
  if (clipped_restitution(hi) > restitution)
    throw std::invalid_argument("restitution " + std::to_string(restitution) +
                                " is below what the clipped linear law can give (beta < 1)");
  for (int i = 0; i < 200 && hi - lo > 1e-17; ++i) {
    const double mid = 0.5 * (lo + hi);
    (clipped_restitution(mid) > restitution ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

PairConstants pair_constants(const MixedMaterial& m, double ra, double rb, double ma, double mb) {
  if (m.profile == Profile::yade_viscel) {
    const double ka = 2.0 * m.modulus * ra, kb = 2.0 * m.modulus_b * rb;
    const double kn = ka * kb / (ka + kb);
    return {ra * rb / (ra + rb), kn, dashpot_coefficient(m.beta, ma * mb / (ma + mb), kn)};
  }
  const double kn = normal_stiffness(m.modulus, ra, rb);
  return {ra * rb / (ra + rb), kn, dashpot_coefficient(m.beta, ma * mb / (ma + mb), kn)};
}

PairConstants wall_constants(const MixedMaterial& m, double r, double mass) {
  const double kn = m.profile == Profile::yade_viscel ? 2.0 * m.modulus * r : normal_stiffness(m.modulus, r, r);
  return {r, kn, dashpot_coefficient(m.beta, mass, kn)};
}

ContactCoefficients pair_coefficients(const MixedMaterial& m, double ra, double rb, double ma,
                                      double mb) {
  return coefficients(m, pair_constants(m, ra, rb, ma, mb));
}

ContactCoefficients wall_coefficients(const MixedMaterial& m, double r, double mass) {
  return coefficients(m, wall_constants(m, r, mass));
}

ContactEnergy contact_energy(const Laws& laws, const ContactCoefficients& c, double overlap,
                             const ContactHistory& h) {
  ContactEnergy e;
  if (overlap > 0.0) {
    if (laws.normal) e.normal = 0.5 * c.kn * overlap * overlap;
    if (laws.tangential) e.shear = 0.5 * h.shear.squaredNorm() / c.ks;
    if (laws.rolling && c.kr > 0.0) e.rolling = 0.5 * h.rolling.squaredNorm() / c.kr;
  }
  if (laws.adhesion) e.adhesion = vdw_potential(c.hamaker, c.req, c.z0, -overlap);
  return e;
}

}  // namespace ff::model
