#include "core/model/contact_model.hpp"

#include <cmath>

namespace ff::model {

MixedMaterial mix(const Material& a, const Material& b) {
  const double e = 0.5 * (a.restitution + b.restitution);
  return {
      2.0 * a.modulus * b.modulus / (a.modulus + b.modulus),
      damping_ratio(e),
      0.5 * (a.stiffness_ratio + b.stiffness_ratio),
      0.5 * (a.friction + b.friction),
      0.5 * (a.rolling_friction + b.rolling_friction),
      std::sqrt(a.hamaker * b.hamaker),
      0.5 * (a.z0 + b.z0),
  };
}

namespace {
ContactCoefficients coefficients(const MixedMaterial& m, double kn, double req, double mc) {
  ContactCoefficients c{};
  c.kn = kn;
  c.ks = kn / m.stiffness_ratio;
  c.eta_n = dashpot_coefficient(m.beta, mc, c.kn);
  c.eta_s = dashpot_coefficient(m.beta, mc, c.ks);  // beta_s = beta_n (Section 2.1)
  c.kr = rolling_stiffness(c.ks, req);
  c.friction = m.friction;
  c.rolling_friction = m.rolling_friction;
  c.req = req;
  c.hamaker = m.hamaker;
  c.z0 = m.z0;
  return c;
}
}  // namespace

ContactCoefficients pair_coefficients(const MixedMaterial& m, double ra, double rb, double ma,
                                      double mb) {
  return coefficients(m, normal_stiffness(m.modulus, ra, rb), ra * rb / (ra + rb),
                      ma * mb / (ma + mb));
}

ContactCoefficients wall_coefficients(const MixedMaterial& m, double r, double mass) {
  return coefficients(m, normal_stiffness(m.modulus, r, r), r, mass);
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
