// Single contacts driven along prescribed paths with no integrator: each contact law of
// core/model and their slot composition against the closed forms of docs/model.md (pair
// quantities, mechanical contact, van der Waals force), once for a particle pair and once
// for a particle on a wall (Req = R, m_c = m, kn = 4 Ec R).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "core/model/calibration.hpp"
#include "core/model/contact_model.hpp"
#include "verification/test_support.hpp"

namespace ff {
namespace {

using model::ContactCoefficients;
using model::ContactForces;
using model::ContactGeometry;
using model::ContactHistory;

using ff::test_support::kPi;

// Closed forms here are a handful of flops away from the code's: agreement to a few ulps.
constexpr double kRound = 1e-13;
// Incremental laws summed over O(100) steps accumulate rounding in the history.
constexpr double kSteps = 1e-11;

using ff::test_support::sphere_mass;

void expect_vec_near(const Vec3& got, const Vec3& want, double tol, const std::string& what) {
  EXPECT_LE((got - want).norm(), tol) << what << ": got " << got.transpose() << ", want "
                                      << want.transpose();
}

// Dispatch of the 16 slot combinations to the compile-time composition.
ContactForces evaluate_laws(int laws, const ContactCoefficients& c, const ContactGeometry& g,
                             ContactHistory& h, double dt) {
  switch (laws) {
#define FF_CASE(i) \
  case i: return model::evaluate_contact<bool(i & 1), bool(i & 2), bool(i & 4), bool(i & 8)>(c, g, h, dt);
    FF_CASE(0) FF_CASE(1) FF_CASE(2) FF_CASE(3) FF_CASE(4) FF_CASE(5) FF_CASE(6) FF_CASE(7)
    FF_CASE(8) FF_CASE(9) FF_CASE(10) FF_CASE(11) FF_CASE(12) FF_CASE(13) FF_CASE(14) FF_CASE(15)
#undef FF_CASE
  }
  return {};
}
constexpr int kNormal = 1, kTangential = 2, kRolling = 4, kAdhesion = 8;

// ---------------------------------------------------------------------------------------------
// Damping ratio and mixing (shared by pair and wall contacts).

TEST(DampingRatio, PaperValueForRestitution06) {
  const double beta = model::damping_ratio(0.6);
  // beta = 0.1604 to 4 digits (truncated; the exact value is 0.160494...).
  EXPECT_GE(beta, 0.1604);
  EXPECT_LT(beta, 0.1605);
  // Independent closed form: the damped linear oscillator's restitution
  // exp(-beta pi / sqrt(1 - beta^2)) must give back e (rounding only).
  EXPECT_NEAR(std::exp(-beta * kPi / std::sqrt(1.0 - beta * beta)), 0.6, kRound);
  EXPECT_EQ(model::damping_ratio(1.0), 0.0);  // e = 1: no dashpot at all
}

TEST(Mix, SameMaterialIsIdentityAndMixedRulesHold) {
  model::Material a;
  const model::MixedMaterial same = model::mix(a, a);
  EXPECT_NEAR(same.modulus, a.modulus, kRound * a.modulus);
  EXPECT_NEAR(same.beta, model::damping_ratio(a.restitution), kRound);
  EXPECT_NEAR(same.hamaker, a.hamaker, kRound * a.hamaker);
  EXPECT_NEAR(same.z0, a.z0, kRound * a.z0);
  EXPECT_EQ(same.friction, a.friction);
  EXPECT_EQ(same.rolling_friction, a.rolling_friction);
  EXPECT_EQ(same.stiffness_ratio, a.stiffness_ratio);

  model::Material b;
  b.modulus = 30e6;
  b.restitution = 0.8;
  b.stiffness_ratio = 3.0;
  b.friction = 0.55;
  b.rolling_friction = 0.1;
  b.hamaker = 6.4e-19;
  b.z0 = 1.0e-9;
  const model::MixedMaterial m = model::mix(a, b);
  // moduli in series: 2 E1 E2 / (E1 + E2) = 2 * 10 * 30 / 40 MPa = 15 MPa
  EXPECT_NEAR(m.modulus, 15e6, kRound * 15e6);
  EXPECT_NEAR(m.beta, model::damping_ratio(0.7), kRound);
  EXPECT_NEAR(m.stiffness_ratio, 2.5, kRound);
  EXPECT_NEAR(m.friction, 0.45, kRound);
  EXPECT_NEAR(m.rolling_friction, 0.15, kRound);
  EXPECT_NEAR(m.hamaker, 3.2e-19, kRound * 3.2e-19);  // sqrt(1.6 * 6.4) = 3.2
  EXPECT_NEAR(m.z0, 0.85e-9, kRound * 1e-9);
  // mixing is symmetric
  const model::MixedMaterial r = model::mix(b, a);
  EXPECT_EQ(r.modulus, m.modulus);
  EXPECT_EQ(r.beta, m.beta);
  EXPECT_EQ(r.hamaker, m.hamaker);
}

// ---------------------------------------------------------------------------------------------
// The laws, once for a pair and once for a particle on a wall.

class Law : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    wall = GetParam();
    mix = model::mix(mat, mat);
    ma = sphere_mass(ra, mat.density);
    mb = sphere_mass(rb, mat.density);
    if (wall) {
      req = ra;
      mc = ma;
      kn = 4.0 * mat.modulus * ra;
      c = model::wall_coefficients(mix, ra, ma);
    } else {
      req = ra * rb / (ra + rb);
      mc = ma * mb / (ma + mb);
      kn = 2.0 * mat.modulus * (ra + rb);
      c = model::pair_coefficients(mix, ra, rb, ma, mb);
    }
    ks = kn / 2.0;
    beta = -std::log(0.6) / std::sqrt(std::log(0.6) * std::log(0.6) + kPi * kPi);
    n = Vec3(1.0, -2.0, 0.5).normalized();
    t1 = n.cross(Vec3::UnitZ()).normalized();
    t2 = n.cross(t1);
  }

  model::Material mat;
  model::MixedMaterial mix{};
  bool wall = false;
  double ra = 20e-6, rb = 35e-6, ma = 0, mb = 0;
  double req = 0, mc = 0, kn = 0, ks = 0, beta = 0;
  ContactCoefficients c;
  Vec3 n, t1, t2;  // unit normal and an orthonormal tangent basis
  const double dt = 1e-8;
};

TEST_P(Law, Coefficients) {
  EXPECT_NEAR(c.kn, kn, kRound * kn);
  EXPECT_NEAR(c.ks, ks, kRound * ks);
  EXPECT_NEAR(c.eta_n, 2.0 * beta * std::sqrt(mc * kn), kRound * c.eta_n);
  EXPECT_NEAR(c.eta_s, 2.0 * beta * std::sqrt(mc * ks), kRound * c.eta_s);
  EXPECT_NEAR(c.kr, ks * req * req, kRound * c.kr);
  EXPECT_NEAR(c.req, req, kRound * req);
  EXPECT_EQ(c.friction, mat.friction);
  EXPECT_EQ(c.rolling_friction, mat.rolling_friction);
  EXPECT_NEAR(c.hamaker, mat.hamaker, kRound * mat.hamaker);
  EXPECT_NEAR(c.z0, mat.z0, kRound * mat.z0);
  // The restitution of the normal mode with these coefficients is e (Eq. 4, 5): damping ratio
  // eta_n / (2 sqrt(m_c kn)) and the damped oscillator's closed form.
  const double b = c.eta_n / (2.0 * std::sqrt(mc * c.kn));
  EXPECT_NEAR(std::exp(-b * kPi / std::sqrt(1.0 - b * b)), 0.6, 1e-12);
}

TEST_P(Law, NormalForceVsOverlapAndRate) {
  for (double overlap : {1e-10, 1e-8, 2e-7}) {
    for (double rate : {-0.2, 0.0, 0.05}) {
      const model::NormalForce f = model::linear_normal_force(c.kn, c.eta_n, overlap, rate);
      const double want = kn * overlap + 2.0 * beta * std::sqrt(mc * kn) * rate;
      const double scale = kn * overlap + std::abs(c.eta_n * rate);
      EXPECT_NEAR(f.elastic, kn * overlap, kRound * kn * overlap);
      EXPECT_NEAR(f.total, want, kRound * scale);

      // Through the composition: v_contact = -rate n (b approaches a at `rate`), plus a
      // tangential part the normal law must ignore.
      ContactGeometry g{n, overlap, Vec3(-rate * n + 0.3 * t1), Vec3::Zero()};
      ContactHistory h;
      const ContactForces out = model::evaluate_contact<true, false, false, false>(c, g, h, dt);
      expect_vec_near(out.force_on_b, want * n, kRound * scale, "force on b");
      EXPECT_NEAR(out.normal_dashpot, c.eta_n * rate * rate * dt,
                  kRound * c.eta_n * 0.04 * dt + 1e-30);
    }
  }
  // Linear in the overlap: the secant stiffness between any two overlaps is kn.
  const double f1 = model::linear_normal_force(c.kn, c.eta_n, 3e-8, 0.0).total;
  const double f2 = model::linear_normal_force(c.kn, c.eta_n, 7e-8, 0.0).total;
  EXPECT_NEAR((f2 - f1) / 4e-8, kn, 1e-9 * kn);  // difference of nearby values: 1e-9
  // Tensile total near separation (full dashpot): elastic stays >= 0, total may be < 0.
  const model::NormalForce sep = model::linear_normal_force(c.kn, c.eta_n, 1e-12, -1.0);
  EXPECT_GT(sep.elastic, 0.0);
  EXPECT_LT(sep.total, 0.0);
}

// Shear spring loaded along t1, then along t2, then unloaded back and through zero: the spring
// is -ks times the accumulated tangential displacement, whatever the path, while it sticks.
TEST_P(Law, ShearSpringLoadsAndUnloadsLinearly) {
  const double overlap = 1e-7;
  const double limit = mat.friction * kn * overlap;
  const double du = limit / ks / 200.0;  // tangential displacement per step: 1/200 of the cap
  const double speed = du / dt;
  Vec3 spring = Vec3::Zero();
  Vec3 u = Vec3::Zero();
  auto drive = [&](const Vec3& dir, int steps) {
    for (int k = 0; k < steps; ++k) {
      const Vec3 v_t = speed * dir;
      u += du * dir;
      const model::TangentialResult r =
          model::incremental_coulomb(spring, n, v_t, c.ks, c.eta_s, c.friction, kn * overlap, dt);
      ASSERT_FALSE(r.sliding) << "must stick below the cap";
      EXPECT_EQ(r.slip_dissipation, 0.0);
      expect_vec_near(spring, -ks * u, kSteps * limit, "spring = -ks u");
      // dashpot on while sticking
      expect_vec_near(r.force, -ks * u - 2.0 * beta * std::sqrt(mc * ks) * v_t,
                      kSteps * limit + kRound * c.eta_s * speed, "spring + dashpot");
    }
  };
  drive(t1, 80);    // load
  drive(t2, 60);    // load sideways: |u| = 100 du, still half the cap
  drive(-t2, 60);   // unload the sideways part along the same line
  expect_vec_near(spring, -ks * 80 * du * t1, kSteps * limit, "back on the t1 line");
  drive(-t1, 80);   // unload to zero
  EXPECT_LE(spring.norm(), kSteps * limit);
  drive(-t1, 50);   // and through zero: the same line continues
  expect_vec_near(spring, ks * 50 * du * t1, kSteps * limit, "reversed");
}

// Past the Coulomb cap the spring stays at mu Fn_e along -v_t, the dashpot is off, and each
// step's slip dissipates (|trial| - cap) cap / ks. Reversal unloads elastically from the cap.
TEST_P(Law, CoulombCapSlidingAndSlipDissipation) {
  const double overlap = 1e-7;
  const double fn_e = kn * overlap;
  const double limit = mat.friction * fn_e;
  const double du = limit / ks / 40.0;  // the cap is reached after 40 steps
  const double speed = du / dt;
  Vec3 spring = Vec3::Zero();
  double magnitude = 0.0, slip = 0.0, dissipated = 0.0;
  const int forward = 100;
  for (int k = 1; k <= forward; ++k) {
    const double trial = magnitude + ks * du;
    const model::TangentialResult r =
        model::incremental_coulomb(spring, n, speed * t1, c.ks, c.eta_s, c.friction, fn_e, dt);
    dissipated += r.slip_dissipation;
    if (trial <= limit * (1.0 - 1e-9)) {
      magnitude = trial;
      EXPECT_FALSE(r.sliding) << k;
      EXPECT_EQ(r.slip_dissipation, 0.0);
      expect_vec_near(r.force, -magnitude * t1 - c.eta_s * speed * t1, kSteps * limit, "stick");
    } else if (trial >= limit * (1.0 + 1e-9)) {
      EXPECT_TRUE(r.sliding) << k;
      // the dashpot is off while sliding: the force is the capped spring exactly
      EXPECT_EQ(r.force, spring);
      EXPECT_NEAR(spring.norm(), limit, kRound * limit);
      expect_vec_near(spring, -limit * t1, kSteps * limit, "capped along -v_t");
      EXPECT_NEAR(r.slip_dissipation, (trial - limit) * limit / ks, kSteps * limit * du);
      slip += (trial - limit) / ks;
      magnitude = limit;
    } else {
      magnitude = spring.norm();  // within rounding of the cap: either branch is right
    }
  }
  // slip distance = path - elastic stretch at the cap (hysteresis closed form)
  EXPECT_NEAR(slip, forward * du - limit / ks, 1e-9 * forward * du);
  EXPECT_NEAR(dissipated, limit * (forward * du - limit / ks), 1e-9 * limit * forward * du);

  // Reversal: sticks at once and unloads along the line of slope ks from the cap.
  for (int k = 1; k <= 60; ++k) {
    const model::TangentialResult r =
        model::incremental_coulomb(spring, n, -speed * t1, c.ks, c.eta_s, c.friction, fn_e, dt);
    ASSERT_FALSE(r.sliding) << k;
    expect_vec_near(spring, -(limit - k * ks * du) * t1, kSteps * limit, "unload from cap");
    expect_vec_near(r.force, spring + c.eta_s * speed * t1, kRound * limit, "dashpot back on");
  }

  // A drop of the normal force scales the spring back to the new cap, direction kept.
  spring = -0.8 * limit * t2;
  const model::TangentialResult r =
      model::incremental_coulomb(spring, n, Vec3::Zero(), c.ks, c.eta_s, c.friction, 0.5 * fn_e, dt);
  EXPECT_TRUE(r.sliding);
  expect_vec_near(spring, -0.5 * limit * t2, kRound * limit, "scaled to the new cap");
  EXPECT_NEAR(r.slip_dissipation, 0.3 * limit * 0.5 * limit / ks, kRound * limit * limit / ks);

  // Through the composition: shear_dashpot while sticking only, sliding energy while sliding.
  ContactHistory h;
  h.shear = -0.5 * limit * t1;
  ContactGeometry g{n, overlap, Vec3(speed * t1), Vec3::Zero()};
  ContactForces out = model::evaluate_contact<true, true, false, false>(c, g, h, dt);
  EXPECT_NEAR(out.shear_dashpot, c.eta_s * speed * speed * dt, kRound * c.eta_s * speed * speed * dt);
  EXPECT_EQ(out.sliding, 0.0);
  h.shear = -0.999 * limit * t1;
  g.v_contact = 10.0 * speed * t1;
  out = model::evaluate_contact<true, true, false, false>(c, g, h, dt);
  EXPECT_EQ(out.shear_dashpot, 0.0);
  EXPECT_NEAR(out.sliding, (0.999 * limit + 10.0 * ks * du - limit) * limit / ks,
              1e-9 * limit * limit / ks);
  expect_vec_near(out.shear, -limit * t1, kRound * limit, "shear output is the capped spring");
}

// The stored spring is carried into a rotated tangent plane with its magnitude kept.
TEST_P(Law, ShearSpringFollowsTheRotatingTangentPlane) {
  const double fn_e = kn * 1e-7;
  Vec3 spring = 0.2 * fn_e * t1;
  const Vec3 n2 = (n + 0.05 * t1).normalized();  // the contact normal turned by ~3 degrees
  const model::TangentialResult r =
      model::incremental_coulomb(spring, n2, Vec3::Zero(), c.ks, c.eta_s, c.friction, fn_e, dt);
  EXPECT_FALSE(r.sliding);
  EXPECT_NEAR(spring.dot(n2), 0.0, kRound * fn_e);
  EXPECT_NEAR(spring.norm(), 0.2 * fn_e, kRound * fn_e);
  const Vec3 want = (t1 - n2 * n2.dot(t1)).normalized() * 0.2 * fn_e;
  expect_vec_near(spring, want, kRound * fn_e, "projected and rescaled");
}

TEST_P(Law, RollingSpringLoadsAndCaps) {
  const double overlap = 1e-7;
  const double fn_e = kn * overlap;
  const double kr = ks * req * req;
  const double limit = mat.rolling_friction * req * fn_e;
  const double dtheta = limit / kr / 50.0;  // cap after 50 steps
  const double spin = dtheta / dt;
  Vec3 moment = Vec3::Zero();
  double magnitude = 0.0, slip = 0.0;
  for (int k = 1; k <= 120; ++k) {
    const double trial = magnitude + kr * dtheta;
    // w_relative has a twisting part along n that must be ignored
    const Vec3 w = spin * t2 + 3.0 * spin * n;
    const model::RollingResult r = model::rolling_spring_slider(
        moment, n, w, c.kr, c.rolling_friction, c.req, fn_e, dt);
    if (trial <= limit * (1.0 - 1e-9)) {
      magnitude = trial;
      EXPECT_FALSE(r.slipping) << k;
      EXPECT_EQ(r.slip_dissipation, 0.0);
      expect_vec_near(moment, -kr * k * dtheta * t2, kSteps * limit, "moment = -kr theta");
    } else if (trial >= limit * (1.0 + 1e-9)) {
      EXPECT_TRUE(r.slipping) << k;
      expect_vec_near(moment, -limit * t2, kSteps * limit, "capped at mu_r Req Fn_e");
      EXPECT_NEAR(r.slip_dissipation, (trial - limit) * limit / kr, kSteps * limit * dtheta);
      slip += r.slip_dissipation;
      magnitude = limit;
    } else {
      magnitude = moment.norm();
    }
    EXPECT_EQ(r.moment, moment);
  }
  EXPECT_NEAR(slip, limit * (120 * dtheta - limit / kr), 1e-8 * limit * 120 * dtheta);
  // Unloading reverses along the same line.
  for (int k = 1; k <= 30; ++k)
    model::rolling_spring_slider(moment, n, -spin * t2, c.kr, c.rolling_friction, c.req, fn_e, dt);
  expect_vec_near(moment, -(limit - 30 * kr * dtheta) * t2, kSteps * limit, "unload");
}

// No twisting resistance: a relative spin along n gives no rolling moment and no shear.
TEST_P(Law, NoTwistingResistance) {
  const double overlap = 1e-7;
  const double omega = 1e4;  // rad/s about n
  ContactHistory h;
  ContactGeometry g;
  g.n = n;
  g.overlap = overlap;
  // spins along n of both bodies: w x n = 0, so the contact point has no relative velocity
  const Vec3 wa = omega * n, wb = -0.5 * omega * n;
  g.v_contact = (Vec3::Zero() - (rb - overlap / 2) * wb.cross(n)) - (ra - overlap / 2) * wa.cross(n);
  g.w_relative = wa - wb;
  const double rolling_cap = mat.rolling_friction * req * kn * overlap;
  for (int s = 0; s < 20; ++s) {
    const ContactForces out = model::evaluate_contact<true, true, true, false>(c, g, h, dt);
    // only the rounding of w - n (n.w) is left
    EXPECT_LE(out.rolling_moment.norm(), kRound * rolling_cap);
    EXPECT_LE(out.shear.norm(), kRound * kn * overlap);
    expect_vec_near(out.force_on_b, kn * overlap * n, kRound * kn * overlap, "normal only");
  }
  // and a loaded rolling spring is not changed by a pure twist
  h.rolling = 0.3 * mat.rolling_friction * req * kn * overlap * t1;
  const Vec3 before = h.rolling;
  model::evaluate_contact<true, true, true, false>(c, g, h, dt);
  expect_vec_near(h.rolling, before, kRound * before.norm(), "twist leaves the moment");
}

TEST_P(Law, VdwForceAtGaps) {
  const double a = mat.hamaker, z0 = mat.z0, zmax = req / 4.0;
  const double fmax = a * req / (6.0 * z0 * z0);
  auto f = [&](double z) { return model::vdw_force(c.hamaker, c.req, c.z0, z); };
  EXPECT_NEAR(model::vdw_range(req), zmax, kRound * zmax);
  // below z0: linear ramp from 0
  EXPECT_NEAR(f(0.5 * z0), 0.5 * fmax, kRound * fmax);
  EXPECT_NEAR(f(0.1 * z0), 0.1 * fmax, kRound * fmax);
  EXPECT_NEAR(f(1e-6 * z0), 1e-6 * fmax, kRound * fmax);
  // at z0: the maximum
  EXPECT_NEAR(f(z0), fmax, kRound * fmax);
  // above z0: A Req / (6 z^2)
  for (double z : {1.5 * z0, 10.0 * z0, 1e3 * z0, 0.5 * zmax})
    EXPECT_NEAR(f(z), a * req / (6.0 * z * z), kRound * a * req / (6.0 * z * z)) << z;
  // at zmax (included): A Req / (6 Req^2 / 16) = 8 A / (3 Req)
  EXPECT_NEAR(f(zmax), 8.0 * a / (3.0 * req), kRound * 8.0 * a / (3.0 * req));
  // beyond zmax and in overlap (and in perfect contact): nothing
  EXPECT_EQ(f(zmax * (1.0 + 1e-12)), 0.0);
  EXPECT_EQ(f(2.0 * zmax), 0.0);
  EXPECT_EQ(f(0.0), 0.0);
  EXPECT_EQ(f(-1e-9), 0.0);
  // continuous at z0: the ramp's relative slope is 1, the tail's 2, so a relative step eps
  // changes the force by at most 2 eps (plus rounding).
  for (double eps : {1e-6, 1e-9}) {
    EXPECT_NEAR(f(z0 * (1.0 - eps)), fmax, 1.01 * eps * fmax + kRound * fmax);
    EXPECT_NEAR(f(z0 * (1.0 + eps)), fmax, 2.01 * eps * fmax + kRound * fmax);
  }
  // the slopes either side of z0 (the timestep bound uses the steeper): finite differences
  // over 1e-6 z0 carry a relative truncation of ~1e-6.
  const double h = 1e-6 * z0;
  const double ramp_slope = a * req / (6.0 * z0 * z0 * z0);
  EXPECT_NEAR((f(z0) - f(z0 - h)) / h, ramp_slope, 1e-5 * ramp_slope);
  EXPECT_NEAR((f(z0) - f(z0 + h)) / h, 2.0 * ramp_slope, 1e-5 * 2.0 * ramp_slope);
  EXPECT_NEAR(model::vdw_stiffness(a, req, z0), a * req / (3.0 * z0 * z0 * z0),
              kRound * a * req / (z0 * z0 * z0));
}

TEST_P(Law, VdwWellDepthAndPotential) {
  const double a = mat.hamaker, z0 = mat.z0, zmax = req / 4.0;
  const double well = model::vdw_well_depth(a, req, z0);
  // Eq. 11 rearranged with zmax = Req / 4: A Req / (4 z0) - 2 A / 3.
  EXPECT_NEAR(well, a * req / (4.0 * z0) - 2.0 * a / 3.0, kRound * well);
  // The well is the work of the force from contact to zmax: Simpson on the ramp (exact for a
  // linear force) plus Simpson in ln z on the tail (2000 panels: relative error < 1e-10).
  auto f = [&](double z) { return model::vdw_force(a, req, z0, z); };
  double integral = z0 / 6.0 * (f(0.0) + 4.0 * f(0.5 * z0) + f(z0 * (1.0 - 1e-15)));
  const int panels = 2000;
  const double l0 = std::log(z0), l1 = std::log(zmax), hl = (l1 - l0) / panels;
  double tail = 0.0;
  for (int k = 0; k <= panels; ++k) {
    const double z = k == panels ? zmax : std::exp(l0 + k * hl);  // zmax itself is inside
    const double w = (k == 0 || k == panels) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    tail += w * f(z) * z;
  }
  integral += tail * hl / 3.0;
  EXPECT_NEAR(integral, well, 1e-9 * well);

  auto u = [&](double z) { return model::vdw_potential(a, req, z0, z); };
  EXPECT_EQ(u(zmax), 0.0);
  EXPECT_EQ(u(2.0 * zmax), 0.0);
  EXPECT_NEAR(u(0.0), -well, kRound * well);
  EXPECT_NEAR(u(-1e-8), -well, kRound * well);  // flat in overlap: no vdW force there
  EXPECT_NEAR(u(z0), -a * req / 6.0 * (1.0 / z0 - 1.0 / zmax), kRound * well);
  EXPECT_NEAR(u(0.5 * z0), -well + a * req / (12.0 * z0 * z0 * z0) * 0.25 * z0 * z0, kRound * well);
  // continuous at z0 and at zmax
  EXPECT_NEAR(u(z0 * (1.0 - 1e-12)), u(z0 * (1.0 + 1e-12)), 1e-10 * well);
  EXPECT_NEAR(u(zmax * (1.0 - 1e-12)), 0.0, 1e-10 * well);
}

// The composition: each slot on or off, in overlap and in the vdW gap. Expected values are the
// closed forms of the laws that are on; a "none" slot contributes nothing and leaves its
// history alone. With the normal slot off there is no normal load, so the friction and rolling
// caps are zero and the tangential and rolling laws give nothing either.
TEST_P(Law, CompositionOfSlots) {
  const double overlap = 1e-7;
  const double fn_e = kn * overlap;
  const double rate = 0.01;
  const Vec3 v_t = 0.02 * t1 - 0.01 * t2;
  const Vec3 w_t = 50.0 * t2;
  ContactHistory h0;
  h0.shear = 0.3 * mat.friction * fn_e * t2;
  h0.rolling = -0.3 * mat.rolling_friction * req * fn_e * t1;
  const double eta_n = 2.0 * beta * std::sqrt(mc * kn), eta_s = 2.0 * beta * std::sqrt(mc * ks);
  const double kr = ks * req * req;

  for (int laws = 0; laws < 16; ++laws) {
    SCOPED_TRACE("laws " + std::to_string(laws));
    const bool N = laws & kNormal, T = laws & kTangential, R = laws & kRolling;
    const bool A = laws & kAdhesion;
    // in overlap
    {
      ContactGeometry g{n, overlap, Vec3(-rate * n + v_t), Vec3(w_t + 7.0 * n)};
      ContactHistory h = h0;
      const ContactForces out = evaluate_laws(laws, c, g, h, dt);
      const Vec3 spring = h0.shear - ks * v_t * dt;
      const Vec3 moment = h0.rolling - kr * w_t * dt;
      Vec3 shear = Vec3::Zero(), force = Vec3::Zero(), roll = Vec3::Zero();
      if (N) force += (kn * overlap + eta_n * rate) * n;
      if (T && N) shear = spring - eta_s * v_t;
      if (R && N) roll = moment;
      force += shear;
      const double scale = fn_e;
      expect_vec_near(out.force_on_b, force, kSteps * scale, "force on b");
      expect_vec_near(out.shear, shear, kSteps * scale, "shear");
      expect_vec_near(out.rolling_moment, roll, kSteps * scale * req, "rolling moment");
      // history: updated by the laws that are on, untouched by the others
      expect_vec_near(h.shear, T ? (N ? spring : Vec3::Zero()) : h0.shear, kSteps * scale, "shear history");
      expect_vec_near(h.rolling, R ? (N ? moment : Vec3::Zero()) : h0.rolling, kSteps * scale * req,
                      "rolling history");
      EXPECT_NEAR(out.normal_dashpot, N ? eta_n * rate * rate * dt : 0.0, kRound * eta_n * rate * rate * dt);
      EXPECT_NEAR(out.shear_dashpot, (T && N) ? eta_s * v_t.squaredNorm() * dt : 0.0,
                  kRound * eta_s * v_t.squaredNorm() * dt);
      // sticking with the normal slot on; with it off the cap is zero, the capped spring is
      // zero and so is (trial - capped).capped / ks
      EXPECT_EQ(out.sliding, 0.0);
      EXPECT_EQ(out.rolling_slip, 0.0);
      (void)A;  // no vdW in overlap [choice]
    }
    // in the vdW gap: only adhesion acts, and every spring is released
    for (double gap : {0.3 * c.z0, 5.0 * c.z0, 1.1 * req / 4.0}) {
      ContactGeometry g{n, -gap, Vec3(-rate * n + v_t), w_t};
      ContactHistory h = h0;
      const ContactForces out = evaluate_laws(laws, c, g, h, dt);
      const double fv = model::vdw_force(mat.hamaker, req, mat.z0, gap);
      expect_vec_near(out.force_on_b, A ? Vec3(-fv * n) : Vec3::Zero(), kRound * fv, "vdW attracts b to a");
      EXPECT_EQ(out.shear, Vec3::Zero());
      EXPECT_EQ(out.rolling_moment, Vec3::Zero());
      EXPECT_EQ(h.shear, Vec3::Zero());
      EXPECT_EQ(h.rolling, Vec3::Zero());
      EXPECT_EQ(out.normal_dashpot + out.shear_dashpot + out.sliding + out.rolling_slip, 0.0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(PairAndWall, Law, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return i.param ? std::string("Wall") : std::string("Pair");
                         });

}  // namespace
}  // namespace ff
