#include "core/model/contact_model.hpp"

#include <cmath>

namespace ff::model {

MixedMaterial mix(const Material& a, const Material& b) {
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

PairConstants pair_constants(const MixedMaterial& m, double ra, double rb, double ma, double mb) {
  const double kn = normal_stiffness(m.modulus, ra, rb);
  return {ra * rb / (ra + rb), kn, dashpot_coefficient(m.beta, ma * mb / (ma + mb), kn)};
}

PairConstants wall_constants(const MixedMaterial& m, double r, double mass) {
  const double kn = normal_stiffness(m.modulus, r, r);
  return {r, kn, dashpot_coefficient(m.beta, mass, kn)};
}

ContactCoefficients pair_coefficients(const MixedMaterial& m, double ra, double rb, double ma,
                                      double mb) {
  return coefficients(m, pair_constants(m, ra, rb, ma, mb));
}

ContactCoefficients wall_coefficients(const MixedMaterial& m, double r, double mass) {
  return coefficients(m, wall_constants(m, r, mass));
}

ContactEnergy contact_energy(const Slots& slots, const ContactCoefficients& c, double overlap,
                             const ContactHistory& h) {
  ContactEnergy e;
  if (overlap > 0.0) {
    if (slots.normal) e.normal = 0.5 * c.kn * overlap * overlap;
    if (slots.tangential) e.shear = 0.5 * h.shear.squaredNorm() / c.ks;
    if (slots.rolling && c.kr > 0.0) e.rolling = 0.5 * h.rolling.squaredNorm() / c.kr;
  }
  if (slots.adhesion) e.adhesion = vdw_potential(c.hamaker, c.req, c.z0, -overlap);
  return e;
}

}  // namespace ff::model
