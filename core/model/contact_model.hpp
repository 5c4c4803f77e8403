#pragma once
#include <string>
#include <vector>

#include "core/model/adhesion.hpp"
#include "core/model/damping.hpp"
#include "core/model/lanes.hpp"
#include "core/model/normal.hpp"
#include "core/model/rolling.hpp"
#include "core/model/tangential.hpp"
#include "core/model/vec.hpp"

namespace ff::model {

// Material parameters of one species (or of the walls). SI units.
struct Material {
  std::string name;
  double density = 5500.0;
  double modulus = 10e6;          // apparent modulus E_c
  double restitution = 0.6;
  double stiffness_ratio = 2.0;   // kn / ks
  double friction = 0.35;         // mu
  double rolling_friction = 0.2;  // mu_r
  double hamaker = 1.6e-19;       // A
  double z0 = 0.7e-9;             // vdW cut-off
};

// The model profile (case file `model.profile`): the paper's model (docs/model.md), or YADE's built-in
// Law2_ScGeom_ViscElPhys_Basic as it is, so the two codes can be compared at YADE's C++ speed:
// per-body stiffness 2 E R combined in series, restitution by a damping that makes the
// tension-clipped linear law give e exactly, total normal force clipped at zero, Coulomb on the
// clipped total, no shear dashpot (YADE's young/en mode sets cs = 0), no rolling, no vdW.
enum class Profile { paper, yade_viscel };

// The contact laws a run uses (case file `model`): which law is on in each slot ("none"
// switches it off) and the profile they follow. Chosen at run time, dispatched at compile time
// (see Engine), so the inner loop has no virtual calls.
struct Laws {
  bool normal = true;      // "linear_spring_dashpot" | "none"
  bool tangential = true;  // "incremental_coulomb" | "none"
  bool rolling = true;     // "spring_slider" | "none"
  bool adhesion = true;    // "vdw_ramp" | "none"
  Profile profile = Profile::paper;  // yade_viscel: rolling and adhesion are off
};

// The rule of profile yade_viscel (YADE's ViscEl law has no rolling resistance and no vdW):
// the law that breaks it ("rolling" or "adhesion"), or nullptr. The case parser and the engine
// both ask this, with kViscelRule as the reason.
inline const char* viscel_conflict(const Laws& laws) {
  if (laws.profile != Profile::yade_viscel) return nullptr;
  return laws.rolling ? "rolling" : laws.adhesion ? "adhesion" : nullptr;
}
inline constexpr const char* kViscelRule =
    "must be \"none\" with profile yade_viscel (YADE's ViscEl law has no rolling resistance and no vdW)";

// Parameters of one (material a, material b) combination after mixing.
struct MixedMaterial {
  double modulus, beta, stiffness_ratio, friction, rolling_friction, hamaker, z0;
  double shear_per_normal;  // ks / kn = 1 / stiffness_ratio
  double shear_damping;     // eta_s / eta_n = sqrt(ks / kn), as beta_s = beta_n (0: yade_viscel)
  // yade_viscel only: kn = series(2 E_a R_a, 2 E_b R_b), `modulus` is E_a and this E_b
  double modulus_b = 0.0;
  Profile profile = Profile::paper;
};

// What a pair's coefficients need beyond its mixed material; the engine keeps these per pair in
// the neighbour list, computed once per rebuild, since they depend only on the two bodies.
struct PairConstants {
  double req, kn, eta_n;
};

// Coefficients of one contact, from the mixed material and the two bodies. (R: double, or
// Lane4 for four contacts at once; the same for the structs below, see lanes.hpp.)
template <class R>
struct ContactCoefficientsT {
  R kn{}, ks{}, eta_n{}, eta_s{}, kr{};
  R friction{}, rolling_friction{}, req{}, hamaker{}, z0{};
};
using ContactCoefficients = ContactCoefficientsT<double>;

// Contact state carried across steps and neighbour-list rebuilds.
template <class V>
struct ContactHistoryT {
  V shear = V::Zero();    // elastic shear spring force on b
  V rolling = V::Zero();  // rolling moment on a
};
using ContactHistory = ContactHistoryT<Vec3>;

// What one contact evaluation produces. Torques from the shear force are the caller's
// (they need the lever arms); `rolling_moment` acts on a, its opposite on b.
template <class V>
struct ContactForcesT {
  V force_on_b = V::Zero();
  V shear = V::Zero();
  V rolling_moment = V::Zero();
  // energy dissipated this step, per channel
  Real<V> normal_dashpot{}, shear_dashpot{}, sliding{}, rolling_slip{};
};
using ContactForces = ContactForcesT<Vec3>;

template <class V>
struct ContactGeometryT {
  V n;                  // unit normal from a to b
  Real<V> overlap;      // Ra + Rb - d (> 0 in contact), surface gap = -overlap
  V v_contact;          // velocity of b relative to a at the contact point, rotation included
  V w_relative;         // wa - wb
};
using ContactGeometry = ContactGeometryT<Vec3>;

// Pair mixing [choice, documented in docs/model.md]: moduli in series, restitution, stiffness
// ratio, friction, rolling friction and z0 as arithmetic means, Hamaker A12 = sqrt(A1 A2).
// yade_viscel mixes as YADE's Ip2_ViscElMat_ViscElMat_ViscElPhys: per-body stiffnesses in
// series (in pair_constants), restitution as the harmonic mean 2 e1 e2 / (e1 + e2), friction
// tan(min(phi1, phi2)) = min(mu1, mu2), beta from the clipped law (clipped_damping_ratio).
MixedMaterial mix(const Material& a, const Material& b, Profile profile = Profile::paper);

// yade_viscel: restitution of a binary collision under the linear spring-dashpot whose total
// force is clipped at zero (the contact ends when the force vanishes, before the overlap does;
// Schwager & Poeschel 2007): e = exp(-beta/w (pi - atan2(2 beta w, 1 - 2 beta^2))), w = sqrt(1 -
// beta^2), and its inverse (bisection to rounding; throws for e below the beta -> 1 limit).
double clipped_restitution(double beta);
double clipped_damping_ratio(double restitution);

// Eq. 1, 4: the body-dependent constants of a pair (Req, kn, eta_n) and of a particle on a
// wall (Req = R, m_c = m, kn = 4 Ec R [a choice, docs/model.md]). yade_viscel: kn = series(2 E_a R_a,
// 2 E_b R_b) for a pair and 2 E R on a wall (a rigid wall is infinitely stiff in series).
PairConstants pair_constants(const MixedMaterial& m, double ra, double rb, double ma, double mb);
PairConstants wall_constants(const MixedMaterial& m, double r, double mass);

// Eq. 1-7: the mechanical coefficients of a contact from its constants (kn, eta_n, Req) and
// its mixed material's ratios: one contact (R = double), or four at once (R = Lane4, each lane
// its own contact's values), rounding alike.
template <class R>
FF_INLINE ContactCoefficientsT<R> mechanical_coefficients(R kn, R eta_n, R req, R shear_per_normal,
                                                           R shear_damping, R friction, R rolling_friction) {
  ContactCoefficientsT<R> c;
  c.kn = kn;
  c.ks = kn * shear_per_normal;
  c.eta_n = eta_n;
  c.eta_s = eta_n * shear_damping;
  c.kr = rolling_stiffness<R>(c.ks, req);
  c.friction = friction;
  c.rolling_friction = rolling_friction;
  c.req = req;
  return c;
}

// Eq. 1-7: every coefficient of a contact from its constants.
FF_INLINE ContactCoefficients coefficients(const MixedMaterial& m, const PairConstants& k) {
  ContactCoefficients c = mechanical_coefficients<double>(k.kn, k.eta_n, k.req, m.shear_per_normal, m.shear_damping,
                                                          m.friction, m.rolling_friction);
  c.hamaker = m.hamaker;
  c.z0 = m.z0;
  return c;
}

// Eq. 1-7: coefficients of a particle pair.
ContactCoefficients pair_coefficients(const MixedMaterial& m, double ra, double rb, double ma,
                                      double mb);
// The same for a particle on a wall (a particle of infinite radius and mass): Req = R, m_c = m,
// kn = 4 Ec R [a choice, docs/model.md].
ContactCoefficients wall_coefficients(const MixedMaterial& m, double r, double mass);

// A touching contact (overlap > 0): the composition of the laws. Pure apart from the history
// it updates. kClipped (profile yade_viscel): the total normal force is clipped at zero and is
// what the Coulomb cap uses. normal_load is the normal force the Coulomb and rolling caps scale
// with: the elastic part, or with kClipped the clipped total. V: Vec3, or LaneVec3 for four
// contacts at once (the engine's pair pass), rounding alike lane by lane.
template <bool kNormal, bool kTangential, bool kRolling, bool kClipped, class V>
FF_INLINE ContactForcesT<V> evaluate_touching(const ContactCoefficientsT<Real<V>>& c,
                                              const ContactGeometryT<V>& g, ContactHistoryT<V>& h,
                                              double dt) {
  using R = Real<V>;
  ContactForcesT<V> out;
  const R overlap_rate = -g.v_contact.dot(g.n);
  R normal_load = constant<R>(0.0);
  if constexpr (kNormal) {
    const NormalForceT<R> fn = linear_normal_force<R>(c.kn, c.eta_n, g.overlap, overlap_rate);
    if constexpr (kClipped) {
      const R total = select(fn.total > 0.0, fn.total, constant<R>(0.0));
      normal_load = total;
      out.force_on_b = g.n * total;
      out.normal_dashpot = (total - fn.elastic) * overlap_rate * dt;  // work of the non-elastic part
    } else {
      normal_load = fn.elastic;
      out.force_on_b = g.n * fn.total;
      out.normal_dashpot = c.eta_n * overlap_rate * overlap_rate * dt;
    }
  }
  if constexpr (kTangential) {
    const V v_t = g.v_contact - g.n * g.v_contact.dot(g.n);
    const TangentialResultT<V> t = incremental_coulomb<V>(h.shear, g.n, v_t, c.ks, c.eta_s, c.friction,
                                                          normal_load, dt);
    out.shear = t.force;
    out.force_on_b += t.force;
    out.sliding = t.slip_dissipation;
    out.shear_dashpot = select(t.sliding, constant<R>(0.0), c.eta_s * v_t.squaredNorm() * dt);
  }
  if constexpr (kRolling) {
    const RollingResultT<V> r = rolling_spring_slider<V>(h.rolling, g.n, g.w_relative, c.kr,
                                                         c.rolling_friction, c.req, normal_load, dt);
    out.rolling_moment = r.moment;
    out.rolling_slip = r.slip_dissipation;
  }
  return out;
}

// One contact, touching or not: the composition of the laws (see evaluate_touching).
template <bool kNormal, bool kTangential, bool kRolling, bool kAdhesion, bool kClipped = false>
FF_INLINE ContactForces evaluate_contact(const ContactCoefficients& c, const ContactGeometry& g,
                                         ContactHistory& h, double dt) {
  if (g.overlap > 0.0) return evaluate_touching<kNormal, kTangential, kRolling, kClipped>(c, g, h, dt);
  ContactForces out;
  h = ContactHistory{};  // the mechanical contact has ended: its springs are released
  if constexpr (kAdhesion) {
    out.force_on_b = -vdw_force(c.hamaker, c.req, c.z0, -g.overlap) * g.n;
  }
  return out;
}

// Elastic energy stored in a contact and its vdW potential (for the energy ledger).
struct ContactEnergy {
  double normal = 0.0, shear = 0.0, rolling = 0.0, adhesion = 0.0;
};
ContactEnergy contact_energy(const Laws& laws, const ContactCoefficients& c, double overlap,
                             const ContactHistory& h);

// Interaction range beyond contact that the neighbour search must cover for a pair of
// equivalent radius req (zero without adhesion).
inline double interaction_range(const Laws& laws, double req) {
  return laws.adhesion ? vdw_range(req) : 0.0;
}

}  // namespace ff::model
