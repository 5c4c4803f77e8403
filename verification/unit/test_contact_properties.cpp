// Properties of the contact model and of its use by the engine:
// i<->j symmetry, rigid-rotation objectivity, vdW force = -dU/dz, no energy injected over a
// closed loading cycle, one-contact evaluation = the engine's force, neighbour search = brute
// force (with periodic images), contact history carried across a neighbour-list rebuild.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/engine/engine.hpp"
#include "core/model/contact_model.hpp"
#include "core/search/neighbour_list.hpp"
#include "verification/test_support.hpp"

namespace ff {
namespace {

using model::ContactCoefficients;
using model::ContactForces;
using model::ContactGeometry;
using model::ContactHistory;

using ff::test_support::kPi;

using ff::test_support::sphere_mass;

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Vec3 v(g(rng), g(rng), g(rng));
  return v.normalized();
}
Vec3 random_vec(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> g(0.0, scale);
  return Vec3(g(rng), g(rng), g(rng));
}
Vec3 random_tangent(std::mt19937_64& rng, const Vec3& n) {
  Vec3 t = random_unit(rng);
  return (t - n * n.dot(t)).normalized();
}

void expect_vec_near(const Vec3& got, const Vec3& want, double tol, const std::string& what) {
  EXPECT_LE((got - want).norm(), tol) << what << ": got " << got.transpose() << ", want "
                                      << want.transpose();
}

// A body as the engine sees it.
struct Body {
  double r = 0.0, m = 0.0;
  Vec3 x = Vec3::Zero(), v = Vec3::Zero(), w = Vec3::Zero();
};

struct Evaluated {
  ContactForces out;
  Vec3 torque_a, torque_b;  // as core/engine/engine.cpp forms them
  ContactHistory history;   // after the evaluation
  double overlap;
};

// One pair contact evaluated exactly as the engine does: n from a to b, lever arms
// R - overlap / 2, v_contact = (vb - lb wb x n) - (va + la wa x n), w_relative = wa - wb.
Evaluated evaluate_pair(const model::MixedMaterial& mix, const Body& a, const Body& b,
                        ContactHistory h, double dt, Vec3 shift = Vec3::Zero()) {
  const Vec3 d = b.x + shift - a.x;
  const double dist = d.norm();
  const Vec3 n = d / dist;
  const double overlap = a.r + b.r - dist;
  const ContactCoefficients c = model::pair_coefficients(mix, a.r, b.r, a.m, b.m);
  const double la = overlap > 0.0 ? a.r - 0.5 * overlap : a.r;
  const double lb = overlap > 0.0 ? b.r - 0.5 * overlap : b.r;
  ContactGeometry g;
  g.n = n;
  g.overlap = overlap;
  g.v_contact = (b.v - lb * b.w.cross(n)) - (a.v + la * a.w.cross(n));
  g.w_relative = a.w - b.w;
  Evaluated e;
  e.out = model::evaluate_contact<true, true, true, true>(c, g, h, dt);
  e.torque_a = e.out.rolling_moment - la * n.cross(e.out.shear);
  e.torque_b = -e.out.rolling_moment - lb * n.cross(e.out.shear);
  e.history = h;
  e.overlap = overlap;
  return e;
}

// A particle (b) on a plane wall (a, infinite radius and mass), as docs/model.md states it:
// n from the wall to the particle, contact point at -lever n from the centre.
Evaluated evaluate_wall(const model::MixedMaterial& mix, const Body& p, const Vec3& point,
                        const Vec3& normal, const Vec3& v_wall, ContactHistory h, double dt) {
  const double dist = (p.x - point).dot(normal);
  const double overlap = p.r - dist;
  const ContactCoefficients c = model::wall_coefficients(mix, p.r, p.m);
  const double lever = overlap > 0.0 ? p.r - 0.5 * overlap : p.r;
  ContactGeometry g;
  g.n = normal;
  g.overlap = overlap;
  g.v_contact = (p.v + p.w.cross(-lever * normal)) - v_wall;
  g.w_relative = Vec3::Zero() - p.w;
  Evaluated e;
  e.out = model::evaluate_contact<true, true, true, true>(c, g, h, dt);
  e.torque_b = -e.out.rolling_moment + (-lever * normal).cross(e.out.shear);
  e.torque_a = Vec3::Zero();
  e.history = h;
  e.overlap = overlap;
  return e;
}

enum class Regime { Stick, Slide, Gap };

struct RandomPair {
  Body a, b;
  ContactHistory h;
};

// A random loaded pair: radii 10-75 um, overlap up to 1% of the smaller radius (or a vdW gap),
// random velocities and spins, a stored history at half (Stick) or 1.5 times (Slide) its cap.
RandomPair random_pair(std::mt19937_64& rng, Regime regime, const model::Material& mat,
                       const model::MixedMaterial& mix) {
  std::uniform_real_distribution<double> radius(10e-6, 75e-6), unit(0.0, 1.0);
  RandomPair p;
  p.a.r = radius(rng);
  p.b.r = radius(rng);
  p.a.m = sphere_mass(p.a.r, mat.density);
  p.b.m = sphere_mass(p.b.r, mat.density);
  const Vec3 n = random_unit(rng);
  const double rmin = std::min(p.a.r, p.b.r);
  const double req = p.a.r * p.b.r / (p.a.r + p.b.r);
  double overlap;
  if (regime == Regime::Gap) {
    // log-uniform gap over (0.05 z0, 0.9 zmax)
    const double lo = std::log(0.05 * mat.z0), hi = std::log(0.9 * req / 4.0);
    overlap = -std::exp(lo + (hi - lo) * unit(rng));
  } else {
    overlap = (0.001 + 0.009 * unit(rng)) * rmin;
  }
  p.a.x = random_vec(rng, 20e-6);
  p.b.x = p.a.x + (p.a.r + p.b.r - overlap) * n;
  p.a.v = random_vec(rng, 0.05);
  p.b.v = random_vec(rng, 0.05);
  p.a.w = random_vec(rng, 0.05 / p.a.r);
  p.b.w = random_vec(rng, 0.05 / p.b.r);
  if (regime != Regime::Gap) {
    const double kn = 2.0 * mix.modulus * (p.a.r + p.b.r);
    const double fraction = regime == Regime::Stick ? 0.5 : 1.5;
    p.h.shear = fraction * mix.friction * kn * overlap * random_tangent(rng, n);
    p.h.rolling = fraction * mix.rolling_friction * req * kn * overlap * random_tangent(rng, n);
  }
  return p;
}

const char* regime_name(Regime r) {
  return r == Regime::Stick ? "stick" : r == Regime::Slide ? "slide" : "gap";
}

// ---------------------------------------------------------------------------------------------

// Swapping a and b (n -> -n, v_contact -> -v_contact, w_relative -> -w_relative, the stored
// spring and moment -> their opposites) gives the opposite force, the two torques exchanged,
// the opposite new history and the same dissipation. Angular momentum is conserved: the shear
// acts at one point of both bodies ((xb - xa) x F_b + T_a + T_b = 0).
TEST(ContactSymmetry, SwappingTheBodiesGivesOppositeForcesAndExchangedTorques) {
  std::mt19937_64 rng(20240601);
  model::Material ma, mb;
  mb.modulus = 25e6;
  mb.restitution = 0.5;
  mb.friction = 0.5;
  mb.rolling_friction = 0.1;
  mb.hamaker = 3e-19;
  const model::MixedMaterial mix_ab = model::mix(ma, mb), mix_ba = model::mix(mb, ma);
  const double dt = 2e-9;
  int sliding = 0;
  for (Regime regime : {Regime::Stick, Regime::Slide, Regime::Gap})
    for (int s = 0; s < 200; ++s) {
      SCOPED_TRACE(std::string(regime_name(regime)) + " sample " + std::to_string(s));
      const RandomPair p = random_pair(rng, regime, ma, mix_ab);
      const Evaluated ab = evaluate_pair(mix_ab, p.a, p.b, p.h, dt);
      ContactHistory swapped;
      swapped.shear = -p.h.shear;
      swapped.rolling = -p.h.rolling;
      const Evaluated ba = evaluate_pair(mix_ba, p.b, p.a, swapped, dt);
      const double f = ab.out.force_on_b.norm();
      ASSERT_GT(f, 0.0);
      // every value below is the same arithmetic on negated inputs: a few ulps
      const double tol = 1e-13 * f;
      const double rmax = std::max(p.a.r, p.b.r);
      expect_vec_near(ba.out.force_on_b, -ab.out.force_on_b, tol, "force");
      expect_vec_near(ba.out.shear, -ab.out.shear, tol, "shear");
      expect_vec_near(ba.torque_a, ab.torque_b, tol * rmax, "torque on b");
      expect_vec_near(ba.torque_b, ab.torque_a, tol * rmax, "torque on a");
      expect_vec_near(ba.history.shear, -ab.history.shear, tol, "shear history");
      expect_vec_near(ba.history.rolling, -ab.history.rolling, tol * rmax, "rolling history");
      EXPECT_NEAR(ba.out.normal_dashpot, ab.out.normal_dashpot, 1e-13 * ab.out.normal_dashpot);
      EXPECT_NEAR(ba.out.shear_dashpot, ab.out.shear_dashpot, 1e-13 * ab.out.shear_dashpot);
      EXPECT_NEAR(ba.out.sliding, ab.out.sliding, 1e-12 * ab.out.sliding);
      EXPECT_NEAR(ba.out.rolling_slip, ab.out.rolling_slip, 1e-12 * ab.out.rolling_slip);
      // angular momentum balance; the lever arms add up to |xb - xa| to rounding
      const Vec3 l = (p.b.x - p.a.x).cross(ab.out.force_on_b) + ab.torque_a + ab.torque_b;
      EXPECT_LE(l.norm(), 1e-12 * f * rmax) << "angular momentum";
      if (ab.out.sliding > 0.0) ++sliding;
      if (regime == Regime::Gap) {
        EXPECT_EQ(ab.out.shear, Vec3::Zero());
      }
    }
  EXPECT_GE(sliding, 200) << "the Slide samples must slide";
}

// A rigid rotation R of a loaded pair (positions, velocities, spins and the stored history
// rotated) gives R times the force, torques, moment and new history, and the same scalars.
TEST(ContactObjectivity, RigidRotationRotatesEveryVectorAndKeepsScalars) {
  std::mt19937_64 rng(77);
  model::Material mat;
  const model::MixedMaterial mix = model::mix(mat, mat);
  const double dt = 2e-9;
  std::uniform_real_distribution<double> angle(0.1, kPi);
  for (Regime regime : {Regime::Stick, Regime::Slide, Regime::Gap})
    for (int s = 0; s < 100; ++s) {
      SCOPED_TRACE(std::string(regime_name(regime)) + " sample " + std::to_string(s));
      const RandomPair p = random_pair(rng, regime, mat, mix);
      const Mat3 rot = Eigen::AngleAxisd(angle(rng), random_unit(rng)).toRotationMatrix();
      auto rotate = [&](Body b) {
        b.x = rot * b.x;
        b.v = rot * b.v;
        b.w = rot * b.w;
        return b;
      };
      ContactHistory hr;
      hr.shear = rot * p.h.shear;
      hr.rolling = rot * p.h.rolling;
      const Evaluated e0 = evaluate_pair(mix, p.a, p.b, p.h, dt);
      const Evaluated e1 = evaluate_pair(mix, rotate(p.a), rotate(p.b), hr, dt);
      // The overlap (or gap) is a difference of lengths ~1e-4 m; recomputed from rotated
      // positions it carries ~1e-20 m of rounding, up to ~1e-11 relative to a 1 nm gap.
      const double f = e0.out.force_on_b.norm();
      const double tol = 1e-9 * f;
      const double rmax = std::max(p.a.r, p.b.r);
      EXPECT_NEAR(e1.overlap, e0.overlap, 1e-9 * std::abs(e0.overlap));
      expect_vec_near(e1.out.force_on_b, rot * e0.out.force_on_b, tol, "force");
      expect_vec_near(e1.out.shear, rot * e0.out.shear, tol, "shear");
      expect_vec_near(e1.out.rolling_moment, rot * e0.out.rolling_moment, tol * rmax, "moment");
      expect_vec_near(e1.torque_a, rot * e0.torque_a, tol * rmax, "torque a");
      expect_vec_near(e1.torque_b, rot * e0.torque_b, tol * rmax, "torque b");
      expect_vec_near(e1.history.shear, rot * e0.history.shear, tol, "shear history");
      expect_vec_near(e1.history.rolling, rot * e0.history.rolling, tol * rmax, "rolling history");
      EXPECT_NEAR(e1.out.normal_dashpot, e0.out.normal_dashpot, 1e-9 * e0.out.normal_dashpot);
      EXPECT_NEAR(e1.out.shear_dashpot, e0.out.shear_dashpot, 1e-9 * e0.out.shear_dashpot);
      EXPECT_NEAR(e1.out.sliding, e0.out.sliding, 1e-9 * e0.out.sliding);
      EXPECT_NEAR(e1.out.rolling_slip, e0.out.rolling_slip, 1e-9 * e0.out.rolling_slip);
      if (regime == Regime::Slide) {
        EXPECT_GT(e0.out.sliding, 0.0);
      }
      if (regime == Regime::Stick) {
        EXPECT_GT(e0.out.shear_dashpot, 0.0);
      }
    }
}

// F_vdW = -dU/dz: central differences of vdw_potential at gaps over (0, zmax), away from the
// kink at z0 and the end at zmax, from 0.01 z0 up. Step h = 1e-4 z: truncation (h/z)^2 ~ 1e-8
// on the tail (zero on the quadratic ramp); rounding of U ~ E_well is eps E_well / (h F), at
// most ~3e-8 at z = 0.01 z0; so a relative tolerance of 1e-6 is safe and still tight.
TEST(VdwPotential, ForceIsMinusTheDerivativeOfThePotential) {
  model::Material mat;
  const double a = mat.hamaker, z0 = mat.z0;
  int checked = 0;
  for (double req : {5e-6, 10e-6, 75e-6 * 10e-6 / 85e-6, 37.5e-6, 75e-6}) {
    const double zmax = model::vdw_range(req);
    const int points = 400;
    const double l0 = std::log(1e-2 * z0), l1 = std::log(zmax * (1.0 - 1e-3));
    for (int k = 0; k <= points; ++k) {
      const double z = std::exp(l0 + (l1 - l0) * k / points);
      const double h = 1e-4 * z;
      if (std::abs(z - z0) < 2.0 * h || z + h >= zmax) continue;
      const double du = (model::vdw_potential(a, req, z0, z + h) -
                         model::vdw_potential(a, req, z0, z - h)) / (2.0 * h);
      const double f = model::vdw_force(a, req, z0, z);
      ASSERT_GT(f, 0.0);
      EXPECT_NEAR(-du, -f, 1e-6 * f) << "req " << req << " gap " << z;
      ++checked;
    }
    // flat (zero force) in overlap and beyond zmax
    EXPECT_EQ(model::vdw_potential(a, req, z0, -2e-9), model::vdw_potential(a, req, z0, -1e-9));
    EXPECT_EQ(model::vdw_potential(a, req, z0, 1.5 * zmax), model::vdw_potential(a, req, z0, 2 * zmax));
  }
  EXPECT_GT(checked, 1500);
}

// ---------------------------------------------------------------------------------------------
// Closed loading cycles. The contact point of b is driven relative to a along a closed path in
// (overlap, tangential displacement, rolling angle) with a fixed normal: x(s) = -delta(s) n + u(s),
// theta(s), s over whole periods. The work done on the contact, W = -sum (F.dx + M.dtheta) with
// the trapezoid rule (exact for the linear springs), must equal the change of the stored energy
// plus the dissipation the model reports, and can never be negative from an unloaded start.

struct CycleResult {
  double work = 0.0;             // work done on the contact over the whole path
  double stored_start = 0.0, stored_end = 0.0, stored_peak = 0.0;
  double dissipated = 0.0;       // sum of the reported channels
  double worst_balance = 0.0;    // max over the path of |W - dE - D|
  double min_work_per_cycle = 1e300;  // from the start to the end of each cycle
  double peak_shear = 0.0, peak_rolling = 0.0;  // largest spring energies on the path
  bool slid = false;
};

CycleResult drive_cycle(const ContactCoefficients& c, double delta0, double delta1, double u_amp,
                        double theta_amp, int steps, int cycles, double dt) {
  std::mt19937_64 rng(5);
  const Vec3 n = random_unit(rng);
  const Vec3 t1 = random_tangent(rng, n), t2 = n.cross(t1);
  auto delta = [&](double s) { return delta0 + delta1 * std::sin(s); };
  auto position = [&](double s) {
    return Vec3(-delta(s) * n + u_amp * (std::sin(s) * t1 + (1.0 - std::cos(s)) * t2));
  };
  auto angle = [&](double s) {
    return Vec3(theta_amp * ((1.0 - std::cos(s)) * t1 + std::sin(2.0 * s) * t2));
  };
  auto stored = [&](const ContactHistory& h, double d) {
    return 0.5 * c.kn * d * d + 0.5 * h.shear.squaredNorm() / c.ks + 0.5 * h.rolling.squaredNorm() / c.kr;
  };
  CycleResult r;
  ContactHistory h;
  Vec3 f_prev = c.kn * delta0 * n, m_prev = Vec3::Zero();  // at rest at s = 0
  r.stored_start = stored(h, delta0);
  double cycle_start_work = 0.0;
  const int total = steps * cycles;
  for (int k = 1; k <= total; ++k) {
    const double s0 = 2.0 * kPi * (k - 1) / steps, s1 = 2.0 * kPi * k / steps;
    const Vec3 dx = position(s1) - position(s0);
    const Vec3 dtheta = angle(s1) - angle(s0);
    ContactGeometry g{n, delta(s1), Vec3(dx / dt), Vec3(dtheta / dt)};
    const ContactForces out = model::evaluate_contact<true, true, true, true>(c, g, h, dt);
    EXPECT_GE(out.normal_dashpot, 0.0);
    EXPECT_GE(out.shear_dashpot, 0.0);
    EXPECT_GE(out.sliding, 0.0);
    EXPECT_GE(out.rolling_slip, 0.0);
    r.work -= 0.5 * (f_prev + out.force_on_b).dot(dx) + 0.5 * (m_prev + out.rolling_moment).dot(dtheta);
    r.dissipated += out.normal_dashpot + out.shear_dashpot + out.sliding + out.rolling_slip;
    if (out.sliding > 0.0 || out.rolling_slip > 0.0) r.slid = true;
    const double e = stored(h, delta(s1));
    r.stored_peak = std::max(r.stored_peak, e);
    r.peak_shear = std::max(r.peak_shear, 0.5 * h.shear.squaredNorm() / c.ks);
    r.peak_rolling = std::max(r.peak_rolling, 0.5 * h.rolling.squaredNorm() / c.kr);
    r.worst_balance = std::max(r.worst_balance, std::abs(r.work - (e - r.stored_start) - r.dissipated));
    f_prev = out.force_on_b;
    m_prev = out.rolling_moment;
    if (k % steps == 0) {
      r.min_work_per_cycle = std::min(r.min_work_per_cycle, r.work - cycle_start_work);
      cycle_start_work = r.work;
    }
  }
  r.stored_end = stored(h, delta0);
  return r;
}

class LoadingCycle : public ::testing::TestWithParam<bool> {
 protected:
  ContactCoefficients coefficients(const model::Material& mat, double& req) const {
    const model::MixedMaterial mix = model::mix(mat, mat);
    const double ra = 25e-6, rb = 40e-6;
    const double ma = sphere_mass(ra, mat.density), mb = sphere_mass(rb, mat.density);
    req = GetParam() ? ra : ra * rb / (ra + rb);
    return GetParam() ? model::wall_coefficients(mix, ra, ma)
                      : model::pair_coefficients(mix, ra, rb, ma, mb);
  }
};

// e -> 1 (beta = 0) and amplitudes well inside the caps: the cycle is elastic, the work done on
// the contact is the change of stored energy at every point of the path and zero per cycle.
TEST_P(LoadingCycle, ElasticCycleDoesNoNetWork) {
  model::Material mat;
  mat.restitution = 1.0;
  double req = 0.0;
  const ContactCoefficients c = coefficients(mat, req);
  ASSERT_EQ(c.eta_n, 0.0);
  ASSERT_EQ(c.eta_s, 0.0);
  const double delta0 = 5e-8, delta1 = 3e-8, dmin = delta0 - delta1;
  const double u_amp = 0.1 * mat.friction * c.kn * dmin / c.ks;  // |ks u| <= 0.23 of the cap
  const double theta_amp = 0.1 * mat.rolling_friction * req * c.kn * dmin / c.kr;
  const CycleResult r = drive_cycle(c, delta0, delta1, u_amp, theta_amp, 4000, 3, 1e-10);
  EXPECT_FALSE(r.slid);
  EXPECT_EQ(r.dissipated, 0.0);
  // only the rounding of 12000 increments of energies ~ stored_peak is left (measured 3e-15 of
  // the peak); 1e-12 leaves a margin of 300
  EXPECT_LE(std::abs(r.work), 1e-12 * r.stored_peak) << "work per 3 cycles";
  EXPECT_LE(r.worst_balance, 1e-12 * r.stored_peak) << "W = dE along the path";
  EXPECT_NEAR(r.stored_end, r.stored_start, 1e-12 * r.stored_peak);
  // the path really loads the springs: |u| peaks at 2 u_amp at s = pi (a sampled point), the
  // rolling angle at between 2 and sqrt(5) theta_amp
  EXPECT_NEAR(r.peak_shear, 0.5 * c.ks * 4.0 * u_amp * u_amp, 1e-9 * r.peak_shear);
  EXPECT_GE(r.peak_rolling, 0.5 * c.kr * 4.0 * theta_amp * theta_amp * (1.0 - 1e-9));
  EXPECT_LE(r.peak_rolling, 0.5 * c.kr * 5.0 * theta_amp * theta_amp);
}

// Default e = 0.6 and amplitudes three times the caps (sliding and rolling slip, dashpots on,
// a period of 2 us, comparable to the contact's natural period): the contact only takes energy;
// the work done on it matches stored change + reported dissipation.
TEST_P(LoadingCycle, DissipativeCycleTakesEnergyAndBalances) {
  model::Material mat;
  double req = 0.0;
  const ContactCoefficients c = coefficients(mat, req);
  const double delta0 = 5e-8, delta1 = 3e-8;
  const double u_amp = 3.0 * mat.friction * c.kn * delta0 / c.ks;
  const double theta_amp = 3.0 * mat.rolling_friction * req * c.kn * delta0 / c.kr;
  const int steps = 20000;
  const CycleResult r = drive_cycle(c, delta0, delta1, u_amp, theta_amp, steps, 3, 1e-10);
  EXPECT_TRUE(r.slid);
  EXPECT_GT(r.dissipated, 0.0);
  // started unloaded in shear and rolling: each cycle (the first from zero history, and the
  // later ones, whose springs end where the sliding leaves them) takes energy
  EXPECT_GT(r.work, 0.0);
  EXPECT_GE(r.min_work_per_cycle, -1e-10 * r.stored_peak);
  // The trapezoid work and the model's per-step dissipation (eta v_k^2 dt; (trial-cap).cap/k)
  // agree to first order in the step (measured 1.6e-5 of the dissipation at 20000 steps per
  // cycle); 2e-4 leaves a margin of 10.
  EXPECT_LE(r.worst_balance, 2e-4 * r.dissipated);
  EXPECT_NEAR(r.work, r.stored_end - r.stored_start + r.dissipated, 2e-4 * r.dissipated);
}

INSTANTIATE_TEST_SUITE_P(PairAndWall, LoadingCycle, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return i.param ? std::string("Wall") : std::string("Pair");
                         });

// ---------------------------------------------------------------------------------------------
// One-contact evaluation = what the engine applies.

struct Scene {
  World world;
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;  // the interacting pairs (by id)
  std::vector<std::int64_t> on_floor;                         // particles interacting with the floor
};

// Two overlapping particles, a particle on the floor, a pair in a vdW gap and a particle just
// above the floor (vdW ramp), each group far from the others. Optionally y-periodic with the
// overlapping pair straddling the periodic boundary (the engine wraps one of them).
Scene contact_scene(bool periodic) {
  Scene s;
  World& w = s.world;
  model::Material mat;
  w.species = {mat};
  w.wall_materials = {mat};
  w.box.lo = Vec3(-1e-3, -5e-4, -1e-3);
  w.box.hi = Vec3(1e-3, 5e-4, 1e-3);
  w.box.periodic = {false, periodic, false};
  Wall floor;
  floor.name = "floor";
  w.walls.push_back(floor);
  std::mt19937_64 rng(3);
  auto add = [&](std::int64_t id, double r, const Vec3& x) {
    w.particles.add(id, 0, r, mat.density, x, random_vec(rng, 0.05), random_vec(rng, 0.05 / r));
  };
  // overlapping pair, 0.4% of the smaller radius
  {
    const double ra = 30e-6, rb = 45e-6, overlap = 0.004 * ra;
    const Vec3 n = Vec3(0.3, 0.8, -0.2).normalized();
    const Vec3 xa = periodic ? Vec3(0.0, w.box.hi.y() - 20e-6, 5e-4) : Vec3(0.0, 0.0, 5e-4);
    add(10, ra, xa);
    add(11, rb, xa + (ra + rb - overlap) * n);  // beyond hi.y when periodic
    s.pairs.push_back({10, 11});
  }
  // on the floor, 0.3% overlap
  add(20, 25e-6, Vec3(5e-4, 2e-4, 25e-6 * (1.0 - 0.003)));
  s.on_floor.push_back(20);
  // a pair at a vdW gap of 3 z0
  {
    const double ra = 15e-6, rb = 20e-6, gap = 3.0 * mat.z0;
    const Vec3 n = Vec3(-0.5, 0.2, 0.7).normalized();
    const Vec3 xa(-5e-4, -2e-4, 6e-4);
    add(30, ra, xa);
    add(31, rb, xa + (ra + rb + gap) * n);
    s.pairs.push_back({30, 31});
  }
  // on the vdW ramp above the floor
  add(40, 12e-6, Vec3(-5e-4, 2.5e-4, 12e-6 + 0.5 * mat.z0));
  s.on_floor.push_back(40);
  // at the edge of the vdW range (gap 0.98 zmax): found only if the list covers the range
  {
    const double r = 30e-6, gap = 0.98 * model::vdw_range(0.5 * r);
    const Vec3 n = Vec3(0.1, -0.3, 1.0).normalized();
    const Vec3 xa(6e-4, -2.5e-4, 6e-4);
    add(50, r, xa);
    add(51, r, xa + (2.0 * r + gap) * n);
    s.pairs.push_back({50, 51});
  }
  add(60, 20e-6, Vec3(-6e-4, -1e-4, 20e-6 + 0.98 * model::vdw_range(20e-6)));
  s.on_floor.push_back(60);
  return s;
}

// A lookup that fails reports it and hands back NaNs, so every later comparison fails too.
const ContactHistory* missing_history() {
  static ContactHistory h{Vec3::Constant(NAN), Vec3::Constant(NAN)};
  return &h;
}

ContactHistory pair_history(const Engine& e, std::int64_t id_a, std::int64_t id_b) {
  const NeighbourList& l = e.neighbours();
  const Particles& p = e.world().particles;
  for (int i = 0; i + 1 < int(l.row_begin.size()); ++i)
    for (int q = l.row_begin[i]; q < l.row_begin[i + 1]; ++q) {
      const std::int64_t a = p.id[i], b = p.id[l.partner[q]];
      if ((a == id_a && b == id_b) || (a == id_b && b == id_a)) return e.pair_histories()[q];
    }
  ADD_FAILURE() << "pair " << id_a << "-" << id_b << " is not in the neighbour list";
  return *missing_history();
}
// The image shift the list found the pair with, oriented from id_a to id_b.
Vec3 pair_shift(const Engine& e, std::int64_t id_a, std::int64_t id_b) {
  const NeighbourList& l = e.neighbours();
  const Particles& p = e.world().particles;
  for (int i = 0; i + 1 < int(l.row_begin.size()); ++i)
    for (int q = l.row_begin[i]; q < l.row_begin[i + 1]; ++q) {
      const std::int64_t a = p.id[i], b = p.id[l.partner[q]];
      if (a == id_a && b == id_b) return l.shift(q);
      if (a == id_b && b == id_a) return -l.shift(q);
    }
  return Vec3::Constant(NAN);
}
bool pair_is_forward(const Engine& e, std::int64_t id_a, std::int64_t id_b) {
  return e.index_of(id_a) < e.index_of(id_b);  // the half list stores a pair under its lower index
}
const ContactHistory* wall_history(const Engine& e, std::int64_t id, int wall) {
  const NeighbourList& l = e.neighbours();
  const int i = e.index_of(id);
  for (int s = l.wall_begin[i]; s < l.wall_begin[i + 1]; ++s)
    if (l.wall_index[s] == wall) return &e.wall_histories()[s];
  ADD_FAILURE() << "particle " << id << " has no candidate for wall " << wall;
  return missing_history();
}

// Expected force and torque on every particle of the scene from direct evaluations, with
// `positions` (by id, unwrapped) and the stored histories `pair_h` / `wall_h` (in a->b order).
struct Expected {
  std::vector<std::int64_t> id;
  std::vector<Vec3> f, t;
  std::vector<ContactHistory> pair_after, wall_after;
};

Expected expected_forces(const Engine& e, const Scene& s, const std::vector<Vec3>& positions_by_scene,
                         const std::vector<ContactHistory>& pair_h,
                         const std::vector<ContactHistory>& wall_h, double dt,
                         const std::vector<Vec3>& velocities, const std::vector<Vec3>& spins) {
  const World& w = e.world();
  const model::MixedMaterial mix = model::mix(w.species[0], w.species[0]);
  const model::MixedMaterial wall_mix = model::mix(w.species[0], w.wall_materials[0]);
  Expected x;
  const Particles& init = s.world.particles;
  for (std::size_t k = 0; k < init.size(); ++k) {
    x.id.push_back(init.id[k]);
    x.f.push_back(init.mass[k] * w.gravity);
    x.t.push_back(Vec3::Zero());
  }
  auto slot = [&](std::int64_t id) {
    return int(std::find(x.id.begin(), x.id.end(), id) - x.id.begin());
  };
  auto body = [&](std::int64_t id) {
    const int k = slot(id);
    Body b;
    b.r = init.radius[k];
    b.m = init.mass[k];
    b.x = positions_by_scene[k];
    b.v = velocities[k];
    b.w = spins[k];
    return b;
  };
  for (std::size_t q = 0; q < s.pairs.size(); ++q) {
    const auto [ia, ib] = s.pairs[q];
    const Evaluated ev = evaluate_pair(mix, body(ia), body(ib), pair_h[q], dt);
    x.f[slot(ia)] -= ev.out.force_on_b;
    x.f[slot(ib)] += ev.out.force_on_b;
    x.t[slot(ia)] += ev.torque_a;
    x.t[slot(ib)] += ev.torque_b;
    x.pair_after.push_back(ev.history);
  }
  for (std::size_t q = 0; q < s.on_floor.size(); ++q) {
    const std::int64_t id = s.on_floor[q];
    const Evaluated ev = evaluate_wall(wall_mix, body(id), Vec3::Zero(), Vec3::UnitZ(),
                                       Vec3::Zero(), wall_h[q], dt);
    x.f[slot(id)] += ev.out.force_on_b;
    x.t[slot(id)] += ev.torque_b;
    x.wall_after.push_back(ev.history);
  }
  return x;
}

// The engine's next force evaluation predicted from its present state: the drift with the
// half-step velocities (the same arithmetic as Engine::step), positions unwrapped to the
// minimum image of each pair, and the histories the list holds (oriented a -> b).
Expected predict_next_step(const Engine& e, const Scene& s, double dt) {
  const Particles& init = s.world.particles;
  const Particles& p = e.world().particles;
  const std::size_t n = init.size();
  const double half = 0.5 * dt;
  std::vector<Vec3> x(n), v(n), w(n);
  for (std::size_t k = 0; k < n; ++k) {
    const int i = e.index_of(init.id[k]);
    v[k] = p.v[i] + half * p.inv_mass[i] * p.f[i];
    w[k] = p.w[i] + half * p.inv_inertia[i] * p.t[i];
    x[k] = p.x[i] + dt * v[k];
  }
  auto slot = [&](std::int64_t id) {
    return int(std::find(init.id.begin(), init.id.end(), id) - init.id.begin());
  };
  std::vector<ContactHistory> hp, hw;
  for (const auto& [ia, ib] : s.pairs) {
    x[slot(ib)] = x[slot(ia)] + e.world().box.minimum_image(x[slot(ib)] - x[slot(ia)]);
    ContactHistory ab = pair_history(e, ia, ib);  // the list holds it lower index -> higher
    if (!pair_is_forward(e, ia, ib)) {
      ab.shear = -ab.shear;
      ab.rolling = -ab.rolling;
    }
    hp.push_back(ab);
  }
  for (std::int64_t id : s.on_floor) {
    hw.push_back(*wall_history(e, id, 0));
  }
  return expected_forces(e, s, x, hp, hw, dt, v, w);
}

// The engine's forces and torques (by id) against the prediction. Same formulas, possibly with
// a and b exchanged and wrapped coordinates: rounding only, 1e-11 of each value plus 1e-14 of
// the largest force (for the near-cancelling sums on a particle).
void check_forces(const Engine& e, const Scene& s, const Expected& want, const std::string& stage) {
  double scale = 0.0;
  for (const Vec3& f : want.f) scale = std::max(scale, f.norm());
  const Particles& p = e.world().particles;
  for (std::size_t k = 0; k < want.id.size(); ++k) {
    const int i = e.index_of(want.id[k]);
    expect_vec_near(p.f[i], want.f[k], 1e-11 * want.f[k].norm() + 1e-14 * scale,
                    stage + " force on " + std::to_string(want.id[k]));
    expect_vec_near(p.t[i], want.t[k],
                    1e-11 * want.t[k].norm() + 1e-14 * scale * s.world.particles.radius[k],
                    stage + " torque on " + std::to_string(want.id[k]));
  }
}

// The histories the engine stored in that evaluation against the prediction (1e-11 relative).
void check_histories(const Engine& e, const Scene& s, const Expected& want, const std::string& stage) {
  auto near = [&](const Vec3& got, const Vec3& ref, const std::string& what) {
    expect_vec_near(got, ref, 1e-11 * ref.norm(), stage + " " + what);
  };
  for (std::size_t q = 0; q < s.pairs.size(); ++q) {
    const auto [ia, ib] = s.pairs[q];
    ContactHistory h = pair_history(e, ia, ib);
    if (!pair_is_forward(e, ia, ib)) {
      h.shear = -h.shear;
      h.rolling = -h.rolling;
    }
    near(h.shear, want.pair_after[q].shear, "pair shear history");
    near(h.rolling, want.pair_after[q].rolling, "pair rolling history");
  }
  for (std::size_t q = 0; q < s.on_floor.size(); ++q) {
    const ContactHistory& h = *wall_history(e, s.on_floor[q], 0);
    near(h.shear, want.wall_after[q].shear, "wall shear history");
    near(h.rolling, want.wall_after[q].rolling, "wall rolling history");
  }
}

class EngineForces : public ::testing::TestWithParam<bool> {};

TEST_P(EngineForces, EqualOneContactEvaluationPlusGravity) {
  const Scene scene = contact_scene(GetParam());
  model::Laws laws;
  EngineOptions opt;
  opt.dt = 0.1 * timestep_bound(scene.world, laws).dt_critical;
  opt.skin = 1e-9;  // a near-zero skin: the list must cover the vdW range by itself
  Engine e(scene.world, laws, opt);
  const Particles& init = scene.world.particles;
  const std::size_t n = init.size();

  // 1. The constructor's evaluation: positions and velocities as given, no history, dt = 0.
  std::vector<ContactHistory> none_p(scene.pairs.size()), none_w(scene.on_floor.size());
  const Expected first = expected_forces(e, scene, init.x, none_p, none_w, 0.0, init.v, init.w);
  check_forces(e, scene, first, "constructor");
  // every particle of the scene has an interaction 1000 times above check_forces' tolerance,
  // so an interaction the engine missed would show
  double scale = 0.0;
  for (const Vec3& f : first.f) scale = std::max(scale, f.norm());
  for (std::size_t k = 0; k < n; ++k)
    EXPECT_GT((first.f[k] - init.mass[k] * scene.world.gravity).norm(),
              1e3 * (1e-11 * first.f[k].norm() + 1e-14 * scale))
        << "particle " << init.id[k] << " has no interaction";

  // 2. Steps with history: predict each next evaluation from the engine's state, compare.
  for (int step = 1; step <= 3; ++step) {
    const Expected next = predict_next_step(e, scene, opt.dt);
    e.step();
    check_forces(e, scene, next, "step " + std::to_string(step));
    check_histories(e, scene, next, "step " + std::to_string(step));
  }
  EXPECT_GT(pair_history(e, 10, 11).shear.norm(), 0.0) << "the overlapping pair carries a spring";
  EXPECT_GT(wall_history(e, 20, 0)->rolling.norm(), 0.0) << "the floor contact carries a moment";
}

INSTANTIATE_TEST_SUITE_P(OpenAndPeriodic, EngineForces, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return i.param ? std::string("PeriodicY") : std::string("Open");
                         });

// ---------------------------------------------------------------------------------------------
// Neighbour search = brute force.

struct SearchCase {
  const char* name;
  bool px, py;
  double lx, ly;  // box lengths
  bool adhesion;
  double skin;
};

Particles random_particles(int count, const PeriodicBox& box, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> radius(10e-6, 75e-6), unit(0.0, 1.0);
  std::vector<std::int64_t> ids(count);
  for (int k = 0; k < count; ++k) ids[k] = 1000 + 7 * k;
  std::shuffle(ids.begin(), ids.end(), rng);  // ids unrelated to the index
  Particles p;
  const Vec3 lo = box.lo, len = box.length();
  for (int k = 0; k < count; ++k) {
    Vec3 x(lo.x() + len.x() * unit(rng), lo.y() + len.y() * unit(rng), lo.z() + len.z() * unit(rng));
    // a third of them within 80 um of a face of a periodic axis (both sides), some at the corner
    if (k % 3 == 0)
      for (int a = 0; a < 2; ++a)
        if (box.periodic[a] && (a == 1 || k % 2 == 0)) {
          const double off = 80e-6 * unit(rng);
          x[a] = (k / 3) % 2 ? lo[a] + off : box.hi[a] - off;
        }
    p.add(ids[k], 0, radius(rng), 5500.0, x, Vec3::Zero(), Vec3::Zero());
  }
  // exactly on the lower face and just below the upper face of each periodic axis
  for (int a = 0; a < 2; ++a)
    if (box.periodic[a]) {
      Vec3 x = lo + 0.5 * len;
      x[a] = lo[a];
      p.add(900000 + a, 0, 60e-6, 5500.0, x, Vec3::Zero(), Vec3::Zero());
      x[a] = std::nextafter(box.hi[a], lo[a]);
      x[2] += 20e-6;
      p.add(900010 + a, 0, 70e-6, 5500.0, x, Vec3::Zero(), Vec3::Zero());
    }
  return p;
}

// The list cut-offs cover contact plus the law's range plus the skin (closed forms): a pair or
// a wall the engine would find interacting is always a candidate.
TEST(NeighbourCutoff, CoversContactPlusVdwRangePlusSkin) {
  model::Laws on, off;
  off.adhesion = false;
  Wall adhesive, plain;
  plain.adhesion = false;
  for (double ra : {10e-6, 33e-6, 75e-6})
    for (double rb : {10e-6, 50e-6, 75e-6})
      for (double skin : {0.0, 2.5e-6}) {
        const double req = ra * rb / (ra + rb);
        const double tol = 1e-15 * (ra + rb);  // a few additions
        EXPECT_NEAR(pair_cutoff(on, ra, rb, skin), ra + rb + req / 4.0 + skin, tol);
        EXPECT_NEAR(pair_cutoff(off, ra, rb, skin), ra + rb + skin, tol);
        EXPECT_NEAR(wall_cutoff(on, adhesive, ra, skin), ra + ra / 4.0 + skin, tol);
        EXPECT_NEAR(wall_cutoff(on, plain, ra, skin), ra + skin, tol);
        EXPECT_NEAR(wall_cutoff(off, adhesive, ra, skin), ra + skin, tol);
      }
  Particles p;
  p.add(0, 0, 20e-6, 5500.0, Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
  p.add(1, 0, 60e-6, 5500.0, Vec3::UnitX(), Vec3::Zero(), Vec3::Zero());
  EXPECT_NEAR(max_pair_cutoff(p, on, 1e-6), 120e-6 + 7.5e-6 + 1e-6, 1e-18);
}

void PrintTo(const SearchCase& c, std::ostream* os) { *os << c.name; }

class NeighbourSearch : public ::testing::TestWithParam<SearchCase> {};

TEST_P(NeighbourSearch, EqualsBruteForceWithCorrectImages) {
  const SearchCase sc = GetParam();
  std::mt19937_64 rng(101);
  PeriodicBox box;
  box.lo = Vec3(-2e-4, 1e-4, 0.0);
  box.hi = box.lo + Vec3(sc.lx, sc.ly, 6e-4);
  box.periodic = {sc.px, sc.py, false};
  model::Laws laws;
  laws.adhesion = sc.adhesion;
  int cross_boundary = 0;
  std::size_t total_pairs = 0;
  for (int trial = 0; trial < 3; ++trial) {
    const Particles p = random_particles(300, box, rng);
    NeighbourList list;
    list.build(p, box, {}, 0.0, laws, sc.skin);
    std::vector<std::pair<std::int64_t, std::int64_t>> found, oracle;
    for (int i = 0; i < int(p.size()); ++i)
      for (int q = list.row_begin[i]; q < list.row_begin[i + 1]; ++q) {
        const int j = list.partner[q];
        found.emplace_back(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]));
        // the stored image shift reproduces the minimum image
        const Vec3 d_list = p.x[j] + list.shift(q) - p.x[i];
        const Vec3 d_min = box.minimum_image(p.x[j] - p.x[i]);
        expect_vec_near(d_list, d_min, 1e-12 * (sc.lx + sc.ly), "image shift");
        if (list.shift(q).squaredNorm() > 0.0) ++cross_boundary;
      }
    for (const auto& [i, j] : brute_force_pairs(p, box, laws, sc.skin))
      oracle.emplace_back(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]));
    std::sort(found.begin(), found.end());
    std::sort(oracle.begin(), oracle.end());
    EXPECT_TRUE(std::adjacent_find(found.begin(), found.end()) == found.end()) << "duplicate pair";
    EXPECT_EQ(found, oracle);
    ASSERT_GT(oracle.size(), 100u);  // dense enough to matter
    total_pairs += oracle.size();
    // the transpose gives each pair its own slot among its partner's columns, in pair order
    std::vector<int> seen(list.pair_count(), 0);
    for (int q = 0; q < int(list.pair_count()); ++q) {
      const int c = list.pair_column[q], j = list.partner[q];
      ASSERT_GE(c, list.column_begin[j]);
      ASSERT_LT(c, list.column_begin[j + 1]);
      ++seen[c];
      if (q > 0 && list.partner[q - 1] == j) EXPECT_GT(c, list.pair_column[q - 1]);
    }
    EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int v) { return v == 1; }));
  }
  if (sc.px || sc.py) EXPECT_GT(cross_boundary, 20) << "pairs across the periodic boundary";
  else EXPECT_EQ(cross_boundary, 0);
  (void)total_pairs;
}

// The pair pass decides touching from the squared distance outside a thin band about contact^2;
// it must agree with the laws' test, contact - sqrt(dist2) > 0, everywhere, the band's edges and
// the last ulps about contact^2 included.
TEST(PairClassification, TouchingFromTheSquareAgreesWithTheRoot) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> pos(0.0, 1.0);
  int touching = 0, apart = 0;
  for (int k = 0; k < 20000; ++k) {
    const double contact = 20e-6 + 280e-6 * pos(rng);
    const double square = contact * contact;
    double dist2 = square;
    if (k % 4 == 0) dist2 = square * (1.0 + 4e-14 * (pos(rng) - 0.5));  // across the band
    else if (k % 4 == 1) dist2 = square * (1.0 + 0.2 * (pos(rng) - 0.5));
    else
      for (int s = int(64 * pos(rng)) - 32; s != 0; s += s > 0 ? -1 : 1)  // ulps about contact^2
        dist2 = std::nextafter(dist2, s > 0 ? INFINITY : 0.0);
    const bool root = contact - std::sqrt(dist2) > 0.0;
    EXPECT_EQ(touches(dist2, contact), root) << "contact " << contact << ", dist2 " << dist2;
    (root ? touching : apart)++;
  }
  EXPECT_GT(touching, 5000);
  EXPECT_GT(apart, 5000);
}

// Threads split the rows of the search: the list must not depend on how many there are (the
// force passes' sums follow its order).
TEST(NeighbourSearch, ListIsTheSameForAnyThreadCount) {
  std::mt19937_64 rng(7);
  PeriodicBox box;
  box.lo = Vec3(0.0, 0.0, 0.0);
  box.hi = Vec3(1.2e-3, 8e-4, 6e-4);
  box.periodic = {false, true, false};
  const Particles p = random_particles(600, box, rng);
  Wall floor;
  floor.name = "floor";
  std::vector<NeighbourList> lists(3);
  for (int threads = 1; threads <= 3; ++threads)
    lists[threads - 1].build(p, box, {floor}, 0.0, model::Laws{}, 2.5e-6, threads);
  ASSERT_GT(lists[0].pair_count(), 1000u);
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(lists[k].row_begin, lists[0].row_begin) << k + 1 << " threads";
    EXPECT_EQ(lists[k].partner, lists[0].partner) << k + 1 << " threads";
    EXPECT_EQ(lists[k].image, lists[0].image) << k + 1 << " threads";
    EXPECT_EQ(lists[k].pair_column, lists[0].pair_column) << k + 1 << " threads";
    EXPECT_EQ(lists[k].wall_index, lists[0].wall_index) << k + 1 << " threads";
  }
}

INSTANTIATE_TEST_SUITE_P(
    RandomPolydisperse, NeighbourSearch,
    ::testing::Values(
        SearchCase{"Open", false, false, 1.2e-3, 8e-4, true, 0.0},
        SearchCase{"OpenNoVdwSkin", false, false, 1.2e-3, 8e-4, false, 5e-6},
        SearchCase{"PeriodicY", false, true, 1.2e-3, 8e-4, true, 0.0},
        SearchCase{"PeriodicYSkin", false, true, 1.2e-3, 8e-4, true, 5e-6},
        // y period ~2.3 cut-offs: two cells, a neighbour cell seen through both images
        SearchCase{"PeriodicYTwoCells", false, true, 1.2e-3, 3.7e-4, true, 2.5e-6},
        SearchCase{"PeriodicXY", true, true, 1.0e-3, 8e-4, true, 0.0},
        SearchCase{"PeriodicXYNoVdw", true, true, 1.0e-3, 8e-4, false, 2.5e-6},
        SearchCase{"PeriodicXYTwoCells", true, true, 3.5e-4, 3.4e-4, true, 0.0}),
    [](const ::testing::TestParamInfo<SearchCase>& i) { return std::string(i.param.name); });

// ---------------------------------------------------------------------------------------------
// Contact history across a neighbour-list rebuild.

// An oblique collision with spin, a particle sliding and rolling on the floor: after 40 steps
// both contacts carry shear and rolling history. One engine is forced to rebuild its list; the
// other is not. The rebuild must not change anything: bit-identical histories and trajectories.
World sheared_world() {
  World w;
  model::Material mat;
  w.species = {mat};
  w.wall_materials = {mat};
  w.box.lo = Vec3(-1e-3, -1e-3, -1e-3);
  w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
  Wall floor;
  floor.name = "floor";
  w.walls.push_back(floor);
  const double ra = 30e-6, rb = 40e-6;
  const Vec3 n = Vec3(1.0, 0.3, 0.2).normalized();
  const Vec3 t = n.cross(Vec3::UnitZ()).normalized();
  const Vec3 xa(0.0, 0.0, 4e-4);
  w.particles.add(1, 0, ra, mat.density, xa, 0.2 * n + 0.15 * t, Vec3(3e3, -1e3, 2e3));
  w.particles.add(2, 0, rb, mat.density, xa + (ra + rb - 0.002 * ra) * n, -0.2 * n - 0.15 * t,
                  Vec3(-1e3, 2e3, 500.0));
  const double rc = 20e-6;
  w.particles.add(3, 0, rc, mat.density, Vec3(4e-4, 3e-4, rc * (1.0 - 0.002)),
                  Vec3(0.1, 0.05, -0.2), Vec3(2e3, 4e3, -1e3));
  return w;
}

TEST(HistoryAcrossRebuild, ForcedRebuildChangesNothing) {
  const World world = sheared_world();
  model::Laws laws;
  EngineOptions opt;
  opt.dt = 0.02 * timestep_bound(world, laws).dt_critical;  // ~100 steps per collision
  Engine rebuilt(world, laws, opt), reference(world, laws, opt);
  rebuilt.run(40);
  reference.run(40);
  ASSERT_EQ(rebuilt.rebuilds(), reference.rebuilds());
  const ContactHistory hp = pair_history(rebuilt, 1, 2);
  const ContactHistory* hw = wall_history(rebuilt, 3, 0);
  ASSERT_GT(hp.shear.norm(), 0.0);
  ASSERT_GT(hp.rolling.norm(), 0.0);
  ASSERT_GT(hw->shear.norm(), 0.0);
  ASSERT_GT(hw->rolling.norm(), 0.0);

  rebuilt.walls_changed();  // forces a rebuild at the next step
  rebuilt.step();
  reference.step();
  EXPECT_EQ(rebuilt.rebuilds(), reference.rebuilds() + 1);
  auto same = [](const ContactHistory& a, const ContactHistory& b) {
    return a.shear == b.shear && a.rolling == b.rolling;
  };
  ContactHistory a = pair_history(rebuilt, 1, 2), b = pair_history(reference, 1, 2);
  if (pair_is_forward(rebuilt, 1, 2) != pair_is_forward(reference, 1, 2)) {
    a.shear = -a.shear;
    a.rolling = -a.rolling;
  }
  EXPECT_TRUE(same(a, b)) << "pair history: " << a.shear.transpose() << " vs " << b.shear.transpose();
  EXPECT_TRUE(same(*wall_history(rebuilt, 3, 0), *wall_history(reference, 3, 0))) << "wall history";

  // and the runs stay bit-identical through the rest of the contact and after it
  for (int s = 0; s < 300; ++s) {
    rebuilt.step();
    reference.step();
  }
  const Particles& p = rebuilt.world().particles;
  const Particles& q = reference.world().particles;
  for (std::int64_t id : {1, 2, 3}) {
    const int i = rebuilt.index_of(id), j = reference.index_of(id);
    EXPECT_EQ(p.x[i], q.x[j]) << id;
    EXPECT_EQ(p.v[i], q.v[j]) << id;
    EXPECT_EQ(p.w[i], q.w[j]) << id;
  }
}

// A rebuild that reverses the order of a sheared pair in the particle store (the space-filling
// curve reorders them): the list then holds the pair under the other particle, so the stored
// spring and moment must change sign with the orientation. The pair sits at a cell corner with
// its particles in diagonal cells, A at the lower x and the higher y. The store runs in slabs
// across the axis with the most cells: x at first (a tie of 2 x 2 cells), so A comes first; a
// particle far from everything is then moved 5 cells down in y, so y has the most cells and B,
// at the lower y, comes first.
TEST(HistoryAcrossRebuild, SurvivesAReorderingOfThePair) {
  Scene s;
  World& w = s.world;
  model::Material mat;
  w.species = {mat};
  w.wall_materials = {mat};
  w.gravity = Vec3::Zero();
  w.box.lo = Vec3(-1e-3, -1e-3, -1e-3);
  w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
  model::Laws laws;
  EngineOptions opt;
  opt.skin = 2.5e-6;
  const double ra = 30e-6, rb = 40e-6, rc = 10e-6;
  w.particles.add(3, 0, rc, mat.density, Vec3::Zero(), Vec3::Zero(), Vec3::Zero());  // the origin
  const double cell = max_pair_cutoff(
      [&] {
        Particles p;
        p.add(0, 0, rb, mat.density, Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
        return p;
      }(),
      laws, opt.skin);
  const Vec3 corner(cell, cell, 0.0);
  const Vec3 n = Vec3(1.0, -1.0, 0.0).normalized();  // from A (x-cell 0, y-cell 1) to B (1, 0)
  const Vec3 t = Vec3::UnitZ();
  const double d = ra + rb - 0.003 * ra;
  w.particles.add(1, 0, ra, mat.density, corner - 0.5 * d * n, 0.1 * n + 0.2 * t, Vec3(1e3, 2e3, 0.0));
  w.particles.add(2, 0, rb, mat.density, corner + 0.5 * d * n, -0.1 * n - 0.2 * t, Vec3(0.0, -1e3, 5e2));
  s.pairs.push_back({1, 2});
  opt.dt = 0.02 * timestep_bound(w, laws).dt_critical;
  Engine e(w, laws, opt);
  e.run(40);
  ASSERT_TRUE(pair_is_forward(e, 1, 2)) << "A before B in the store";
  ASSERT_GT(pair_history(e, 1, 2).shear.norm(), 0.0);
  ASSERT_GT(pair_history(e, 1, 2).rolling.norm(), 0.0);

  e.world().particles.x[e.index_of(3)] = Vec3(0.0, -5.0 * cell, 0.0);  // y now has the most cells
  e.walls_changed();
  const std::int64_t rebuilds = e.rebuilds();
  const Expected next = predict_next_step(e, s, opt.dt);
  e.step();
  ASSERT_EQ(e.rebuilds(), rebuilds + 1);
  ASSERT_FALSE(pair_is_forward(e, 1, 2)) << "the rebuild must have reversed the pair's order";
  check_forces(e, s, next, "after the reordering rebuild");
  check_histories(e, s, next, "after the reordering rebuild");
  // and it stays right in the steps after
  for (int step = 0; step < 5; ++step) {
    const Expected later = predict_next_step(e, s, opt.dt);
    e.step();
    check_histories(e, s, later, "later");
  }
}

// The same across a periodic boundary: a particle of the sheared pair leaves the box, the
// forced rebuild wraps it to the other side and the pair is then found through a periodic
// image; its history must follow it. The wrapped coordinate changes the rounding of later
// steps, so the engines are compared to 1e-12 at the rebuild and 1e-9 after 60 more steps.
TEST(HistoryAcrossRebuild, FollowsAPairThroughThePeriodicWrap) {
  World world = sheared_world();
  world.box.lo = Vec3(-1e-3, -2.5e-4, -1e-3);
  world.box.hi = Vec3(1e-3, 2.5e-4, 1e-3);
  world.box.periodic = {false, true, false};
  // particle 2 sits at +y of particle 1 and moves in +y: put it 2 nm inside the upper face
  Particles& p0 = world.particles;
  ASSERT_GT(p0.v[1].y(), 0.0);
  const double dy = world.box.hi.y() - 2e-9 - p0.x[1].y();
  p0.x[0].y() += dy;
  p0.x[1].y() += dy;
  p0.x[2].y() = 0.0;
  model::Laws laws;
  EngineOptions opt;
  opt.dt = 0.02 * timestep_bound(world, laws).dt_critical;
  Engine rebuilt(world, laws, opt), reference(world, laws, opt);
  rebuilt.run(40);
  reference.run(40);
  ASSERT_EQ(rebuilt.rebuilds(), reference.rebuilds());
  ASSERT_GT(rebuilt.world().particles.x[rebuilt.index_of(2)].y(), world.box.hi.y())
      << "particle 2 has left the box";
  EXPECT_EQ(pair_shift(rebuilt, 1, 2), Vec3::Zero());
  ASSERT_GT(pair_history(rebuilt, 1, 2).shear.norm(), 0.0);

  rebuilt.walls_changed();
  rebuilt.step();
  reference.step();
  EXPECT_EQ(rebuilt.rebuilds(), reference.rebuilds() + 1);
  EXPECT_LT(rebuilt.world().particles.x[rebuilt.index_of(2)].y(), world.box.hi.y()) << "wrapped";
  EXPECT_GT(pair_shift(rebuilt, 1, 2).norm(), 0.0) << "found through an image after the wrap";
  auto compare = [&](double tol, const char* stage) {
    ContactHistory a = pair_history(rebuilt, 1, 2), b = pair_history(reference, 1, 2);
    if (pair_is_forward(rebuilt, 1, 2) != pair_is_forward(reference, 1, 2)) {
      a.shear = -a.shear;
      a.rolling = -a.rolling;
    }
    ASSERT_GT(b.shear.norm(), 0.0) << stage;
    ASSERT_GT(b.rolling.norm(), 0.0) << stage;
    expect_vec_near(a.shear, b.shear, tol * b.shear.norm(), std::string(stage) + " shear history");
    expect_vec_near(a.rolling, b.rolling, tol * b.rolling.norm(), std::string(stage) + " rolling history");
  };
  compare(1e-12, "at the rebuild");
  rebuilt.run(60);
  reference.run(60);
  compare(1e-9, "60 steps later");
}

}  // namespace
}  // namespace ff
