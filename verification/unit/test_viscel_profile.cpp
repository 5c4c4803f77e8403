// Profile yade_viscel (YADE's Law2_ScGeom_ViscElPhys_Basic): single contacts against closed
// forms — series stiffness, the clipped normal force, Coulomb on the clipped total, no shear
// dashpot, the clipped law's damping ratio — and a 1D collision integrated finely.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/cases/case_file.hpp"
#include "core/model/contact_model.hpp"
#include "verification/test_support.hpp"

namespace ff {
namespace {

using model::Profile;
using ff::test_support::kPi;
constexpr double kRound = 1e-13;

model::Material material(double modulus, double e, double mu) {
  model::Material m;
  m.modulus = modulus;
  m.restitution = e;
  m.friction = mu;
  return m;
}

model::ContactForces clipped(const model::ContactCoefficients& c, const model::ContactGeometry& g,
                             model::ContactHistory& h, double dt) {
  return model::evaluate_contact<true, true, false, false, true>(c, g, h, dt);
}

TEST(ViscelProfile, StiffnessIsPerBodyTwoERInSeries) {
  const model::Material a = material(10e6, 0.6, 0.35), b = material(30e6, 0.6, 0.35);
  const model::MixedMaterial m = model::mix(a, b, Profile::yade_viscel);
  const double ra = 20e-6, rb = 35e-6, ma = 1e-10, mb = 3e-10;
  const model::PairConstants k = model::pair_constants(m, ra, rb, ma, mb);
  const double ka = 2 * 10e6 * ra, kb = 2 * 30e6 * rb;
  EXPECT_NEAR(k.kn, 1.0 / (1.0 / ka + 1.0 / kb), kRound * k.kn);
  // equal materials: YADE's kn = 2 E R1 R2 / (R1 + R2)
  const model::PairConstants same = model::pair_constants(model::mix(a, a, Profile::yade_viscel), ra, rb, ma, mb);
  EXPECT_NEAR(same.kn, 2 * 10e6 * ra * rb / (ra + rb), kRound * same.kn);
  // a rigid wall is infinitely stiff in series: kn = 2 E R with the particle's modulus
  const model::PairConstants wall = model::wall_constants(m, ra, ma);
  EXPECT_NEAR(wall.kn, 2 * 10e6 * ra, kRound * wall.kn);
  // the dashpot of the pair: eta_n = 2 beta sqrt(m_c kn) with the clipped law's beta
  EXPECT_NEAR(k.eta_n, 2 * m.beta * std::sqrt(ma * mb / (ma + mb) * k.kn), kRound * k.eta_n);
  // ks/kn = 1/stiffness_ratio (YADE's poisson), no shear dashpot (YADE's young/en mode: cs = 0)
  const model::ContactCoefficients c = model::coefficients(m, k);
  EXPECT_NEAR(c.ks, 0.5 * c.kn, kRound * c.kn);
  EXPECT_EQ(c.eta_s, 0.0);
}

TEST(ViscelProfile, MixingAsYadeIp2) {
  const model::MixedMaterial m =
      model::mix(material(10e6, 0.5, 0.3), material(10e6, 0.8, 0.5), Profile::yade_viscel);
  EXPECT_NEAR(model::clipped_restitution(m.beta), 2 * 0.5 * 0.8 / 1.3, 1e-12) << "harmonic mean of e";
  EXPECT_EQ(m.friction, 0.3) << "tan(min(phi1, phi2))";
}

// Schwager & Poeschel 2007: with the force clipped at zero the contact ends when kx + cx' = 0.
// Independent check of the closed form: the damped sine x = v/w e^{-zt} sin(wt) (unit mass and
// stiffness), its end where x + 2 z x' = 0 found by bisection, e = -x'(end) / v.
TEST(ViscelProfile, ClippedRestitutionClosedFormAndInverse) {
  for (double beta : {0.05, 0.18, 0.4, 0.69, 0.8}) {
    const double w = std::sqrt(1 - beta * beta);
    auto x = [&](double t) { return std::exp(-beta * t) * std::sin(w * t) / w; };
    auto v = [&](double t) { return std::exp(-beta * t) * (std::cos(w * t) - beta / w * std::sin(w * t)); };
    double lo = 0.5 * kPi / w * 0.5, hi = kPi / w;  // the force changes sign once in between
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      ((x(mid) + 2 * beta * v(mid) > 0) ? lo : hi) = mid;
    }
    EXPECT_NEAR(model::clipped_restitution(beta), -v(lo), 1e-12) << "beta " << beta;
    EXPECT_NEAR(model::clipped_damping_ratio(model::clipped_restitution(beta)), beta, 1e-12);
  }
  EXPECT_EQ(model::clipped_damping_ratio(1.0), 0.0);
  // e = 0.6: YADE 2023.02a's iterative solve gave cn/(2 sqrt(m kn)) = 0.180813 (measured here)
  EXPECT_NEAR(model::clipped_damping_ratio(0.6), 0.180858, 1e-6);
  EXPECT_THROW(model::clipped_damping_ratio(0.0), std::invalid_argument);
}

TEST(ViscelProfile, NormalForceClippedAtZero) {
  model::ContactCoefficients c;
  c.kn = 1000;
  c.eta_n = 1e-3;
  c.ks = 500;
  c.friction = 0.35;
  model::ContactGeometry g{Vec3::UnitZ(), 1e-8, Vec3(0, 0, 5e-3), Vec3::Zero()};  // separating
  model::ContactHistory h;
  // Fn = kn d + eta rate = 1e-5 - 5e-6: compressive, transmitted as is
  model::ContactForces f = clipped(c, g, h, 1e-9);
  EXPECT_NEAR(f.force_on_b.z(), 1000 * 1e-8 - 1e-3 * 5e-3, kRound * 1e-5);
  // separating fast: the total would be tensile (1e-5 - 2e-5); clipped to zero, no attraction
  g.v_contact = Vec3(0, 0, 2e-2);
  f = clipped(c, g, h, 1e-9);
  EXPECT_EQ(f.force_on_b.z(), 0.0);
  // what the clipped dashpot took out: (total - elastic) x rate x dt = kn d x rate x dt
  EXPECT_NEAR(f.normal_dashpot, 1e-5 * 2e-2 * 1e-9, kRound * 2e-16);
  // the paper law on the same path is tensile (PFC "full" dashpot)
  model::ContactHistory hp;
  EXPECT_LT((model::evaluate_contact<true, true, false, false>(c, g, hp, 1e-9).force_on_b.z()), 0.0);
}

TEST(ViscelProfile, CoulombCapOnTheClippedTotalAndNoDashpotWhileSliding) {
  model::ContactCoefficients c;
  c.kn = 1000;
  c.eta_n = 1e-3;
  c.ks = 500;
  c.eta_s = 0.0;
  c.friction = 0.35;
  const double dt = 1e-7;
  // approaching (rate 2e-3: total = 1e-5 + 2e-6) and sliding along x fast
  model::ContactGeometry g{Vec3::UnitZ(), 1e-8, Vec3(1.0, 0, -2e-3), Vec3::Zero()};
  model::ContactHistory h;
  const model::ContactForces f = clipped(c, g, h, dt);
  const double total = 1000 * 1e-8 + 1e-3 * 2e-3;
  EXPECT_NEAR(f.shear.norm(), 0.35 * total, kRound * 1e-5) << "cap on the total, not on kn d";
  EXPECT_NEAR(f.shear.x(), -0.35 * total, kRound * 1e-5);
  // separating so the total clips to zero: no friction at all
  g.v_contact = Vec3(1.0, 0, 2e-2);
  EXPECT_EQ(clipped(c, g, h, dt).shear.norm(), 0.0);
  // sticking: the spring alone (no shear dashpot in this profile)
  model::ContactHistory h2;
  g.v_contact = Vec3(1e-6, 0, 0);
  const model::ContactForces s = clipped(c, g, h2, dt);
  EXPECT_NEAR(s.shear.x(), -500 * 1e-6 * dt, kRound * 1e-10);
  EXPECT_EQ(s.shear_dashpot, 0.0);
}

// A 1D binary collision integrated with a fine leapfrog: restitution of the clipped law equals e.
TEST(ViscelProfile, CollisionRestitutionIsE) {
  const model::MixedMaterial m = model::mix(material(10e6, 0.6, 0.35), material(10e6, 0.6, 0.35), Profile::yade_viscel);
  const double r = 25e-6, mass = 4.0 / 3.0 * kPi * r * r * r * 5500;
  const model::PairConstants k = model::pair_constants(m, r, r, mass, mass);
  const model::ContactCoefficients c = model::coefficients(m, k);
  const double mc = mass / 2, dt = 1e-4 * std::sqrt(mc / c.kn);
  double x = 0, v = 0.1;  // overlap and its rate
  model::ContactHistory h;
  for (int s = 0; s < 10000000 && x >= 0; ++s) {
    const model::ContactGeometry g{Vec3::UnitZ(), x > 0 ? x : 1e-300, Vec3(0, 0, -v), Vec3::Zero()};
    const double f = clipped(c, g, h, dt).force_on_b.z();
    v -= f / mc * dt;
    x += v * dt;
    if (f == 0.0 && v < 0) break;  // the force has vanished: the contact is over
  }
  EXPECT_NEAR(-v / 0.1, 0.6, 1e-3);
}

TEST(ViscelProfile, CaseFileProfileTurnsRollingAndVdwOff) {
  io::json doc = {{"case_type", "scene"}, {"duration", 1e-3},
                  {"domain", {{"lo", {0, 0, 0}}, {"hi", {1e-3, 1e-3, 1e-3}}}},
                  {"particles", {{{"radius", 1e-5}, {"position", {5e-4, 5e-4, 5e-4}}}}},
                  {"model", {{"profile", "yade_viscel"}}}};
  const cases::CaseFile c = cases::parse_case(doc);
  EXPECT_EQ(c.canonical["model"]["profile"], "yade_viscel");
  EXPECT_EQ(c.canonical["model"]["rolling"], "none");
  EXPECT_EQ(c.canonical["model"]["adhesion"], "none");
  EXPECT_TRUE(c.common().laws.profile == Profile::yade_viscel);
  doc["model"]["adhesion"] = "vdw_ramp";
  try {
    cases::parse_case(doc);
    FAIL() << "vdW with yade_viscel must be refused";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.path(), "$.model.adhesion");
  }
  doc["model"] = {{"profile", "pfc"}};
  EXPECT_THROW(cases::parse_case(doc), io::InputError);
  doc.erase("model");
  EXPECT_EQ(cases::parse_case(doc).canonical["model"]["profile"], "paper");
}

}  // namespace
}  // namespace ff
