// Stability of velocity Verlet at the timestep bound (docs/model.md, Eq. 13), and the energy ledger.
//
// For an undamped linear oscillator velocity Verlet is stable exactly for dt < 2/omega: the
// recursion x_{n+1} = (2 - omega^2 dt^2) x_n - x_{n-1} has |eigenvalues| = 1 for omega dt < 2
// and one eigenvalue below -1 above it. Each test below builds a configuration whose linearised
// dynamics is such an oscillator, with omega from an independent closed form, and checks that at
// 0.98 x 2/omega the amplitude stays within a factor 2 over thousands of periods while at
// 1.02 x 2/omega it grows by more than 100x.
//
// The mechanical contact is unilateral (it exists only in overlap), so a bare pair in contact just
// springs apart after half a period. Each oscillator is therefore preloaded: by a (scaled) gravity
// against a wall, or by two walls squeezing the particles. The perturbations are a small fraction
// of the preload overlap, and the divergence is declared before the amplitude reaches the preload,
// so the contacts stay closed and the dynamics stays linear throughout.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "core/engine/engine.hpp"
#include "core/model/calibration.hpp"
#include "verification/test_support.hpp"

namespace ff {
namespace {

using ff::test_support::kPi;

double mass_of(double r, double rho) { return 4.0 / 3.0 * kPi * r * r * r * rho; }

model::Material elastic_material(const std::string& name) {
  model::Material m;
  m.name = name;
  m.restitution = 1.0;  // beta = 0: undamped
  return m;
}

Wall plane(const std::string& name, const Vec3& point, const Vec3& normal) {
  Wall w;
  w.name = name;
  w.point = point;
  w.normal = normal;
  return w;
}

const model::ModeBound* find_mode(const model::TimestepBound& b, const std::string& mode) {
  for (const auto& m : b.modes)
    if (m.mode == mode) return &m;
  return nullptr;
}

// Highest angular frequency of two bodies held by springs ka, kb to fixed walls and kc to each
// other: the larger eigenvalue of M^-1 K, K = [[ka + kc, -kc], [-kc, kb + kc]], M = diag(ma, mb).
double two_body_omega_max(double ka, double kb, double kc, double ma, double mb) {
  const double a = (ka + kc) / ma, d = (kb + kc) / mb;
  return std::sqrt(0.5 * (a + d) + std::sqrt(0.25 * (a - d) * (a - d) + kc * kc / (ma * mb)));
}

// Amplitude history of one run: the largest |deviation| over a reference window at the start,
// over the run, and over its end.
struct Growth {
  double early = 0.0;       // max over the first `window` steps (the reference amplitude)
  double late = 0.0;        // max over the last `window` steps
  double overall = 0.0;     // max over the run
  long steps_to_100x = -1;  // first step at which the deviation exceeded 100 x early
};

// Runs `steps` steps (or until the deviation exceeds 100x the reference, when `stop_at_100x`),
// measuring the scalar deviation from equilibrium.
Growth measure(Engine& e, long steps, long window, bool stop_at_100x,
               const std::function<double(const Engine&)>& deviation) {
  Growth g;
  for (long s = 1; s <= steps; ++s) {
    e.step();
    const double d = std::abs(deviation(e));
    g.overall = std::max(g.overall, d);
    if (s <= window) g.early = std::max(g.early, d);
    if (s > steps - window) g.late = std::max(g.late, d);
    if (s > window && g.steps_to_100x < 0 && d > 100.0 * g.early) {
      g.steps_to_100x = s;
      if (stop_at_100x) break;
    }
  }
  return g;
}

// Below the limit the numerical oscillation advances ~2.7 rad per step: a 200-step reference
// holds many periods and the run is 100x longer. Above it the unstable eigenvalue is ~ -1.49
// per step at 1.02 x the limit, so the reference must be the first few steps (4 steps sample
// the initial amplitude) and 100x is reached after ~12 more.
constexpr long kStableWindow = 200;
constexpr long kStableSteps = 20000;
constexpr long kUnstableWindow = 4;
constexpr long kUnstableSteps = 200;

Growth run_stable(Engine& e, const std::function<double(const Engine&)>& dev) {
  return measure(e, kStableSteps, kStableWindow, false, dev);
}
Growth run_unstable(Engine& e, const std::function<double(const Engine&)>& dev) {
  return measure(e, kUnstableSteps, kUnstableWindow, true, dev);
}

void expect_bounded(const Growth& g, const char* what) {
  EXPECT_GT(g.early, 0.0) << what << ": the perturbation must be visible";
  EXPECT_LE(g.overall, 2.0 * g.early)
      << what << ": amplitude stays within a factor 2 below the limit";
  EXPECT_GE(g.late, 0.5 * g.early) << what << ": and does not decay either (undamped)";
}

void expect_diverges(const Growth& g, const char* what) {
  EXPECT_GT(g.early, 0.0) << what << ": the perturbation must be visible";
  EXPECT_GT(g.steps_to_100x, 0) << what << ": amplitude must grow by > 100x above the limit (max "
                                << g.overall / g.early << "x)";
}

// ---------------------------------------------------------------------------------------------
// Normal mode on a wall: a particle resting on the floor under gravity g, normal slot only. The
// linearised motion about z_eq = R - m g / kn is a mass-spring with omega^2 = kn / m, kn = 4 Ec R:
// exactly the bound's wall_normal mode. Gravity is scaled so the static overlap is 1e-4 R.

struct WallNormal {
  double r = 10e-6;
  model::Material mat = elastic_material("elastic");
  double m() const { return mass_of(r, mat.density); }
  double kn() const { return 4.0 * mat.modulus * r; }
  double limit() const { return 2.0 / std::sqrt(kn() / m()); }
  double overlap() const { return 1e-4 * r; }
  double g() const { return kn() * overlap() / m(); }

  Engine make(double dt) const {
    World w;
    w.gravity = Vec3(0, 0, -g());
    w.species = {mat};
    w.wall_materials = {mat};
    w.box.lo = Vec3(-1e-3, -1e-3, 0);
    w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
    w.walls.push_back(plane("floor", Vec3::Zero(), Vec3::UnitZ()));
    const double v0 = 1e-6 * overlap() / limit();  // moves the particle by ~1e-6 of the overlap
    w.particles.add(0, 0, r, mat.density, Vec3(0, 0, r - overlap()), Vec3(0, 0, v0), Vec3::Zero());
    model::Laws laws{true, false, false, false};
    EngineOptions opt;
    opt.dt = dt;
    opt.force_timestep = true;
    return Engine(std::move(w), laws, opt);
  }
  double deviation(const Engine& e) const { return e.world().particles.x[0].z() - (r - overlap()); }
};

TEST(Stability, WallNormalModeAtTwoOverOmega) {
  const WallNormal c;
  {
    Engine probe = c.make(c.limit());
    const model::ModeBound* b = find_mode(probe.bound(), "wall_normal");
    ASSERT_NE(b, nullptr);
    EXPECT_NEAR(b->dt_critical, c.limit(), 1e-12 * c.limit()) << "bound = 2 sqrt(m / 4 Ec R)";
  }
  auto dev = [&](const Engine& e) { return c.deviation(e); };
  Engine below = c.make(0.98 * c.limit());
  expect_bounded(run_stable(below, dev), "wall normal, 0.98");
  Engine above = c.make(1.02 * c.limit());
  const Growth g = run_unstable(above, dev);
  expect_diverges(g, "wall normal, 1.02");
  EXPECT_LT(g.overall, 0.5 * c.overlap()) << "still in linear contact when declared divergent";
}

// ---------------------------------------------------------------------------------------------
// Normal mode of a pair: floor - a - b - ceiling, no gravity, the walls squeeze the column. With
// soft walls (wall contacts ~20x softer than the pair contact) the stiffest mode is dominated by
// the pair spring. Linearised: M x'' = -K x, M = diag(ma, mb),
//   K = [[kwa + kp, -kp], [-kp, kwb + kp]], kp = 2 Ec (Ra + Rb), kwX = 4 Ec*_wall RX
// (Ec*_wall the series-mixed modulus), so omega_max^2 = (a + d)/2 + sqrt(((a - d)/2)^2 +
// kp^2/(ma mb)), a = (kwa + kp)/ma, d = (kwb + kp)/mb. Velocity Verlet is stable iff
// dt < 2/omega_max (the modes decouple).
//
// The pair's tangential-rotation mode is not tested in this column: the two wall contacts' shear
// springs couple four degrees of freedom (x and theta of each body) and no setting of the
// materials removes them. Its wall variant below exercises the same law and the same
// omega^2 = ks (1/m_c + Ra^2/Ia + Rb^2/Ib) with the wall's infinite mass and inertia.

struct PairNormal {
  double ra = 10e-6, rb = 15e-6;
  model::Material mat = elastic_material("elastic");
  model::Material wall_mat = [] {
    model::Material m = elastic_material("soft wall");
    m.modulus = 10e6 / 40.0;
    return m;
  }();
  double e_wall() const {
    return 2.0 * mat.modulus * wall_mat.modulus / (mat.modulus + wall_mat.modulus);
  }
  double ma() const { return mass_of(ra, mat.density); }
  double mb() const { return mass_of(rb, mat.density); }
  double kp() const { return 2.0 * mat.modulus * (ra + rb); }
  double kwa() const { return 4.0 * e_wall() * ra; }
  double kwb() const { return 4.0 * e_wall() * rb; }
  double omega_max() const { return two_body_omega_max(kwa(), kwb(), kp(), ma(), mb()); }
  double limit() const { return 2.0 / omega_max(); }
  // preload force F through the column: every contact carries it
  double force() const { return kp() * 1e-4 * ra; }
  double za() const { return ra - force() / kwa(); }
  double zb() const { return za() + ra + rb - force() / kp(); }
  double zc() const { return zb() + rb - force() / kwb(); }

  Engine make(double dt) const {
    World w;
    w.gravity = Vec3::Zero();
    w.species = {mat};
    w.wall_materials = {wall_mat};
    w.box.lo = Vec3(-1e-3, -1e-3, -1e-3);
    w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
    w.walls.push_back(plane("floor", Vec3::Zero(), Vec3::UnitZ()));
    w.walls.push_back(plane("ceiling", Vec3(0, 0, zc()), -Vec3::UnitZ()));
    const double v0 = 1e-6 * (force() / kp()) / limit();
    w.particles.add(0, 0, ra, mat.density, Vec3(0, 0, za()), Vec3::Zero(), Vec3::Zero());
    w.particles.add(1, 0, rb, mat.density, Vec3(0, 0, zb()), Vec3(0, 0, v0), Vec3::Zero());
    EngineOptions opt;
    opt.dt = dt;
    opt.force_timestep = true;
    return Engine(std::move(w), model::Laws{true, false, false, false}, opt);
  }
  // the pair's overlap change: the coordinate the stiff mode lives on
  double deviation(const Engine& e) const {
    const Particles& p = e.world().particles;
    const int a = e.index_of(0), b = e.index_of(1);
    return (p.x[b].z() - p.x[a].z()) - (zb() - za());
  }
};

TEST(Stability, PairNormalModeAtTwoOverOmega) {
  const PairNormal c;
  const double mc = c.ma() * c.mb() / (c.ma() + c.mb());
  const double pair_limit = 2.0 / std::sqrt(c.kp() / mc);
  {
    Engine probe = c.make(c.limit());
    const model::ModeBound* b = find_mode(probe.bound(), "normal");
    ASSERT_NE(b, nullptr);
    // The bound's pair mode for the smallest pair (a with a: kn = 4 Ec Ra, m_c = ma/2)
    const double aa = 2.0 / std::sqrt(4.0 * c.mat.modulus * c.ra / (0.5 * c.ma()));
    EXPECT_NEAR(b->dt_critical, aa, 1e-12 * aa);
  }
  // With soft walls the column's stiffest mode is the a-b spring within a few percent; the
  // coupling to the walls makes the system stiffer than the isolated pair, never softer (this is
  // why a per-contact bound needs the safety factor 0.2 in a packing).
  EXPECT_LT(c.limit(), pair_limit);
  EXPECT_GT(c.limit(), 0.9 * pair_limit);

  auto dev = [&](const Engine& e) { return c.deviation(e); };
  Engine below = c.make(0.98 * c.limit());
  expect_bounded(run_stable(below, dev), "pair normal, 0.98");
  Engine above = c.make(1.02 * c.limit());
  const Growth g = run_unstable(above, dev);
  expect_diverges(g, "pair normal, 1.02");
  EXPECT_LT(g.overall, 0.5 * c.force() / c.kp()) << "pair contact stays closed";
}

// ---------------------------------------------------------------------------------------------
// Tangential spring coupled with rotation on a wall: the particle rests on the floor under a
// scaled gravity (normal preload), friction high so it never slides, rolling slot off (the
// rolling spring would couple in), tangential kick along x. The contact point displacement u
// obeys u'' = -ks (1/m + L^2/I) u with the lever L = R - delta/2 (the wall does not rotate):
// the bound's wall_tangential_rotation mode (which takes L = R). The normal mode is softer
// (kn/m = 2 ks/m < 3.5 ks/m) and stays stable at 1.02 x the tangential limit.

struct WallTangential {
  double r = 10e-6;
  model::Material mat = [] {
    model::Material m = elastic_material("sticky");
    m.friction = 10.0;
    return m;
  }();
  double m() const { return mass_of(r, mat.density); }
  double inertia() const { return 0.4 * m() * r * r; }
  double kn() const { return 4.0 * mat.modulus * r; }
  double ks() const { return kn() / mat.stiffness_ratio; }
  double overlap() const { return 1e-4 * r; }
  double lever() const { return r - 0.5 * overlap(); }
  double omega() const { return std::sqrt(ks() * (1.0 / m() + lever() * lever() / inertia())); }
  double limit() const { return 2.0 / omega(); }

  Engine make(double dt) const {
    World w;
    w.gravity = Vec3(0, 0, -kn() * overlap() / m());
    w.species = {mat};
    w.wall_materials = {mat};
    w.box.lo = Vec3(-1e-3, -1e-3, 0);
    w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
    w.walls.push_back(plane("floor", Vec3::Zero(), Vec3::UnitZ()));
    // a contact-point velocity worth a shear displacement of ~1e-6 of the friction limit
    const double u_max = 1e-6 * mat.friction * kn() * overlap() / ks();
    w.particles.add(0, 0, r, mat.density, Vec3(0, 0, r - overlap()), Vec3(u_max / limit(), 0, 0),
                    Vec3::Zero());
    EngineOptions opt;
    opt.dt = dt;
    opt.force_timestep = true;
    return Engine(std::move(w), model::Laws{true, true, false, false}, opt);
  }
  // contact-point tangential velocity v_x - L w_y: the mode's velocity coordinate
  static double deviation(const Engine& e, double lever) {
    const Particles& p = e.world().particles;
    return p.v[0].x() - lever * p.w[0].y();
  }
};

TEST(Stability, WallTangentialRotationModeAtTwoOverOmega) {
  const WallTangential c;
  {
    Engine probe = c.make(c.limit());
    const model::ModeBound* b = find_mode(probe.bound(), "wall_tangential_rotation");
    ASSERT_NE(b, nullptr);
    EXPECT_NEAR(b->dt_critical, c.limit(), 1e-4 * c.limit()) << "lever R vs R - delta/2";
    EXPECT_LE(b->dt_critical, c.limit()) << "the bound's lever R is the conservative one";
  }
  auto dev = [&](const Engine& e) { return WallTangential::deviation(e, c.lever()); };
  Engine below = c.make(0.98 * c.limit());
  expect_bounded(run_stable(below, dev), "wall tangential, 0.98");
  Engine above = c.make(1.02 * c.limit());
  const Growth g = run_unstable(above, dev);
  expect_diverges(g, "wall tangential, 1.02");
  // it diverged while sticking: the shear spring (|u| <= |v_t| dt per step, growing) stayed below
  // the Coulomb limit mu kn delta
  const double u_bound = g.overall * 1.02 * c.limit() * 4.0;
  EXPECT_LT(u_bound * c.ks(), c.mat.friction * c.kn() * c.overlap());
}

// ---------------------------------------------------------------------------------------------
// Rolling spring on a wall: preloaded as above, tangential slot off so rotation only feels the
// rolling moment: theta'' = -kr theta / I, kr = ks R^2 (Req = R on a wall): the bound's
// wall_rolling mode, omega^2 = kr / I = 2.5 ks / m. The normal mode (2 ks / m) stays stable at
// 1.02 x the rolling limit.

struct WallRolling {
  double r = 10e-6;
  model::Material mat = [] {
    model::Material m = elastic_material("rolling");
    m.rolling_friction = 10.0;  // never slips
    return m;
  }();
  double m() const { return mass_of(r, mat.density); }
  double inertia() const { return 0.4 * m() * r * r; }
  double kn() const { return 4.0 * mat.modulus * r; }
  double kr() const { return kn() / mat.stiffness_ratio * r * r; }
  double overlap() const { return 1e-4 * r; }
  double limit() const { return 2.0 / std::sqrt(kr() / inertia()); }

  Engine make(double dt) const {
    World w;
    w.gravity = Vec3(0, 0, -kn() * overlap() / m());
    w.species = {mat};
    w.wall_materials = {mat};
    w.box.lo = Vec3(-1e-3, -1e-3, 0);
    w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
    w.walls.push_back(plane("floor", Vec3::Zero(), Vec3::UnitZ()));
    // a spin worth ~1e-6 of the rolling-moment limit mu_r R kn delta
    const double theta = 1e-6 * mat.rolling_friction * r * kn() * overlap() / kr();
    w.particles.add(0, 0, r, mat.density, Vec3(0, 0, r - overlap()), Vec3::Zero(),
                    Vec3(0, theta / limit(), 0));
    EngineOptions opt;
    opt.dt = dt;
    opt.force_timestep = true;
    return Engine(std::move(w), model::Laws{true, false, true, false}, opt);
  }
};

TEST(Stability, WallRollingModeAtTwoOverOmega) {
  const WallRolling c;
  {
    Engine probe = c.make(c.limit());
    const model::ModeBound* b = find_mode(probe.bound(), "wall_rolling");
    ASSERT_NE(b, nullptr);
    EXPECT_NEAR(b->dt_critical, c.limit(), 1e-12 * c.limit()) << "bound = 2 sqrt(I / ks R^2)";
  }
  auto dev = [](const Engine& e) { return e.world().particles.w[0].y(); };
  Engine below = c.make(0.98 * c.limit());
  expect_bounded(run_stable(below, dev), "wall rolling, 0.98");
  Engine above = c.make(1.02 * c.limit());
  const Growth g = run_unstable(above, dev);
  expect_diverges(g, "wall rolling, 1.02");
  // the rolling moment stayed below its cap: |Mr| ~ kr |w| dt < mu_r R kn delta
  EXPECT_LT(c.kr() * g.overall * c.limit(), c.mat.rolling_friction * c.r * c.kn() * c.overlap());
}

// ---------------------------------------------------------------------------------------------
// Rolling of a pair: the soft-wall column of PairNormal with the rolling slot on, tangential off,
// so rotations about y feel only rolling springs: the pair's kr = ks Req^2 and the two wall
// contacts' kr_wX = ks_wX RX^2 (Req = R on a wall). Linearised, the same two-body form as the
// column's normal modes with I for m:
//   Ia theta_a'' = -kr_wa theta_a - kr (theta_a - theta_b),  Ib theta_b'' = ... (a <-> b).
// kn/ks = 0.5 here (a test value: it makes ks and so every kr stiffer than the normal springs),
// so the rolling mode is the stiffest of the column and can be pushed past its limit alone.

TEST(Stability, PairRollingModeAtTwoOverOmega) {
  PairNormal c;
  c.mat.stiffness_ratio = 0.5;
  c.wall_mat.stiffness_ratio = 0.5;
  c.mat.rolling_friction = 10.0;  // the rolling moments never reach their caps
  c.wall_mat.rolling_friction = 10.0;
  const double ia = 0.4 * c.ma() * c.ra * c.ra, ib = 0.4 * c.mb() * c.rb * c.rb;
  const double req = c.ra * c.rb / (c.ra + c.rb);
  const double kr = c.kp() / 0.5 * req * req;
  const double kr_wa = c.kwa() / 0.5 * c.ra * c.ra, kr_wb = c.kwb() / 0.5 * c.rb * c.rb;
  const double limit = 2.0 / two_body_omega_max(kr_wa, kr_wb, kr, ia, ib);
  // the pair's own rolling mode (the bound's formula) is within a few percent of the column's
  const double pair_only = 2.0 / std::sqrt(kr * (1.0 / ia + 1.0 / ib));
  EXPECT_LT(limit, pair_only);
  EXPECT_GT(limit, 0.9 * pair_only);
  // The column's normal modes must be stable at 1.02 x the rolling limit for the test to
  // isolate rolling.
  ASSERT_LT(1.02 * limit * c.omega_max(), 1.9) << "a normal mode would diverge first";
  auto make = [&](double dt) {
    World w;
    w.gravity = Vec3::Zero();
    w.species = {c.mat};
    w.wall_materials = {c.wall_mat};
    w.box.lo = Vec3(-1e-3, -1e-3, -1e-3);
    w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
    w.walls.push_back(plane("floor", Vec3::Zero(), Vec3::UnitZ()));
    w.walls.push_back(plane("ceiling", Vec3(0, 0, c.zc()), -Vec3::UnitZ()));
    // a spin worth ~1e-6 of the pair's rolling-moment cap mu_r Req Fn
    const double cap = c.mat.rolling_friction * req * c.force();
    const double w0 = 1e-6 * cap / kr / limit;
    w.particles.add(0, 0, c.ra, c.mat.density, Vec3(0, 0, c.za()), Vec3::Zero(), Vec3(0, w0, 0));
    w.particles.add(1, 0, c.rb, c.mat.density, Vec3(0, 0, c.zb()), Vec3::Zero(), Vec3::Zero());
    EngineOptions opt;
    opt.dt = dt;
    opt.force_timestep = true;
    return Engine(std::move(w), model::Laws{true, false, true, false}, opt);
  };
  {
    Engine probe = make(limit);
    const model::ModeBound* b = find_mode(probe.bound(), "rolling");
    ASSERT_NE(b, nullptr);
    EXPECT_LE(b->dt_critical, pair_only) << "the bound covers this pair's rolling mode";
  }
  // relative spin wa - wb carries the stiff mode
  auto dev = [](const Engine& e) {
    const Particles& p = e.world().particles;
    return p.w[e.index_of(0)].y() - p.w[e.index_of(1)].y();
  };
  Engine below = make(0.98 * limit);
  expect_bounded(run_stable(below, dev), "pair rolling, 0.98");
  Engine above = make(1.02 * limit);
  expect_diverges(run_unstable(above, dev), "pair rolling, 1.02");
}

// ---------------------------------------------------------------------------------------------
// vdW. The attraction is restoring only on the ramp 0 < z < z0 (F = -k_ramp z towards the wall,
// k_ramp = A R / (6 z0^3) on a wall); above z0 it weakens with distance, |dF/dz| = A R/(3 z^3)
// is an anti-restoring (negative) stiffness, which has no oscillation and hence no Verlet
// stability limit. No configuration oscillates with k_vdW = A Req/(3 z0^3): the bound's vdW
// entry is a Lipschitz bound (max |dF/dz| over the law, reached just above z0), which makes
// every restoring part of the law stable with a margin sqrt(2) on the ramp. So the test hangs a
// particle below a ceiling in the ramp (a scaled gravity pulls it away; the equilibrium is at
// z0/2) and checks the actual limit 2/sqrt(k_ramp/m) = sqrt(2) x the bound's wall_vdw entry.
// Only the adhesion slot is on: nothing else acts at positive gap.

struct WallVdwRamp {
  double r = 10e-6;
  model::Material mat = elastic_material("adhesive");
  double m() const { return mass_of(r, mat.density); }
  double k_ramp() const { return mat.hamaker * r / (6.0 * std::pow(mat.z0, 3)); }
  double limit() const { return 2.0 / std::sqrt(k_ramp() / m()); }
  double z_eq() const { return 0.5 * mat.z0; }

  Engine make(double dt) const {
    World w;
    w.gravity = Vec3(0, 0, -k_ramp() * z_eq() / m());
    w.species = {mat};
    w.wall_materials = {mat};
    w.box.lo = Vec3(-1e-3, -1e-3, -1e-3);
    w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
    w.walls.push_back(plane("ceiling", Vec3::Zero(), -Vec3::UnitZ()));
    const double v0 = 1e-6 * z_eq() / limit();
    w.particles.add(0, 0, r, mat.density, Vec3(0, 0, -(r + z_eq())), Vec3(0, 0, v0), Vec3::Zero());
    EngineOptions opt;
    opt.dt = dt;
    opt.force_timestep = true;
    return Engine(std::move(w), model::Laws{false, false, false, true}, opt);
  }
  double deviation(const Engine& e) const { return e.world().particles.x[0].z() + (r + z_eq()); }
};

TEST(Stability, WallVdwRampLimitAndTheConservativeBound) {
  const WallVdwRamp c;
  {
    Engine probe = c.make(c.limit());
    const model::ModeBound* b = find_mode(probe.bound(), "wall_vdw");
    ASSERT_NE(b, nullptr);
    // docs/model.md's k_vdW = A R/(3 z0^3) = 2 k_ramp: the bound is the ramp's limit / sqrt(2)
    EXPECT_NEAR(b->dt_critical, c.limit() / std::sqrt(2.0), 1e-12 * c.limit());
  }
  auto dev = [&](const Engine& e) { return c.deviation(e); };
  Engine below = c.make(0.98 * c.limit());
  expect_bounded(run_stable(below, dev), "vdW ramp, 0.98");
  Engine above = c.make(1.02 * c.limit());
  const Growth g = run_unstable(above, dev);
  expect_diverges(g, "vdW ramp, 1.02");
  EXPECT_LT(g.overall, c.z_eq()) << "stayed on the ramp (0 < z < z0) while diverging";
  // The bound guarantees stability on the ramp with margin: at the bound itself it is bounded.
  Engine at_bound = c.make(c.limit() / std::sqrt(2.0));
  expect_bounded(run_stable(at_bound, dev), "vdW ramp at the bound");
}

// The pair's vdW ramp, in a hanging chain: a hangs below the ceiling on the wall ramp
// (k_wa = A Ra/(6 z0^3)) and b hangs below a on the pair ramp (k_ab = A Req/(6 z0^3)), gravity
// scaled so both gaps sit inside their ramps. Linearised, the two-body form with kb = 0.
TEST(Stability, PairVdwRampInAHangingChain) {
  const model::Material mat = elastic_material("adhesive");
  const double ra = 15e-6, rb = 10e-6, req = ra * rb / (ra + rb);
  const double ma = mass_of(ra, mat.density), mb = mass_of(rb, mat.density);
  const double unit = mat.hamaker / (6.0 * std::pow(mat.z0, 3));
  const double k_wa = unit * ra, k_ab = unit * req;
  const double limit = 2.0 / two_body_omega_max(k_wa, 0.0, k_ab, ma, mb);
  const double g = 0.5 * mat.z0 * k_wa / (ma + mb);  // wall gap z0/2
  const double z_wa = (ma + mb) * g / k_wa, z_ab = mb * g / k_ab;
  ASSERT_LT(z_ab, mat.z0);
  const double za = -(ra + z_wa), zb = za - (ra + rb + z_ab);
  auto make = [&](double dt) {
    World w;
    w.gravity = Vec3(0, 0, -g);
    w.species = {mat};
    w.wall_materials = {mat};
    w.box.lo = Vec3(-1e-3, -1e-3, -1e-3);
    w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
    w.walls.push_back(plane("ceiling", Vec3::Zero(), -Vec3::UnitZ()));
    const double v0 = 1e-6 * z_ab / limit;
    w.particles.add(0, 0, ra, mat.density, Vec3(0, 0, za), Vec3::Zero(), Vec3::Zero());
    w.particles.add(1, 0, rb, mat.density, Vec3(0, 0, zb), Vec3(0, 0, v0), Vec3::Zero());
    EngineOptions opt;
    opt.dt = dt;
    opt.force_timestep = true;
    return Engine(std::move(w), model::Laws{false, false, false, true}, opt);
  };
  {
    // docs/model.md's per-contact bound (Lipschitz k_vdW = 2 k_ramp, stiffest contact: b on a wall)
    // covers this chain with room to spare
    Engine probe = make(limit);
    EXPECT_LT(probe.bound().dt_critical, limit) << probe.bound().controlling;
  }
  auto dev = [&](const Engine& e) {
    const Particles& p = e.world().particles;
    return (p.x[e.index_of(0)].z() - p.x[e.index_of(1)].z()) - (za - zb);
  };
  Engine below = make(0.98 * limit);
  expect_bounded(run_stable(below, dev), "pair vdW ramp, 0.98");
  Engine above = make(1.02 * limit);
  const Growth gr = run_unstable(above, dev);
  expect_diverges(gr, "pair vdW ramp, 1.02");
  EXPECT_LT(gr.overall, z_ab) << "stayed on the pair ramp";
}

// ---------------------------------------------------------------------------------------------
// The energy ledger of a settling assembly: a few hundred particles in a walled box under
// gravity, at the default safety factor 0.2 x bound. Gravity is scaled (x 200) so the column
// collapses within the run (a few thousand steps of ~1e-8 s would let it fall only ~1 nm at
// 9.81 m/s^2); the ledger's bookkeeping does not depend on g.

struct Assembly {
  World world;
  model::Laws laws;
};

Assembly settling_box(bool dissipative) {
  Assembly a;
  World& w = a.world;
  model::Material m;
  m.name = "powder";
  if (!dissipative) {
    m.restitution = 1.0;
    m.friction = 0.0;
    m.rolling_friction = 0.0;
    a.laws = model::Laws{true, false, false, false};
  } else {
    m.restitution = 0.6;
    m.friction = 0.35;
    m.rolling_friction = 0.2;
    a.laws = model::Laws{true, true, true, false};
  }
  w.species = {m};
  w.wall_materials = {m};
  w.gravity = Vec3(0, 0, -200.0 * 9.81);
  const int nx = 6, ny = 6, nz = 8;
  const double spacing = 24e-6, width = nx * spacing;
  w.box.lo = Vec3(0, 0, 0);
  w.box.hi = Vec3(width, width, 2.0 * nz * spacing);
  w.walls.push_back(plane("floor", Vec3::Zero(), Vec3::UnitZ()));
  w.walls.push_back(plane("x0", Vec3::Zero(), Vec3::UnitX()));
  w.walls.push_back(plane("x1", Vec3(width, 0, 0), -Vec3::UnitX()));
  w.walls.push_back(plane("y0", Vec3::Zero(), Vec3::UnitY()));
  w.walls.push_back(plane("y1", Vec3(0, width, 0), -Vec3::UnitY()));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> radius(8e-6, 11e-6), jitter(-1e-6, 1e-6),
      speed(-0.05, 0.05);
  int id = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const Vec3 x((i + 0.5) * spacing + jitter(rng), (j + 0.5) * spacing + jitter(rng),
                     (k + 0.5) * spacing + 2e-6 + jitter(rng));
        const Vec3 v(speed(rng), speed(rng), speed(rng));
        const Vec3 spin(speed(rng) / 10e-6, speed(rng) / 10e-6, speed(rng) / 10e-6);
        w.particles.add(id++, 0, radius(rng), m.density, x, v, dissipative ? spin : Vec3::Zero());
      }
  return a;
}

struct LedgerRun {
  double max_drift = 0.0;       // max |balance(t) - balance(0)|
  double potential_drop = 0.0;  // gravitational(0) - min_t gravitational(t)
  double dissipated = 0.0;      // total at the end
  double final_kinetic = 0.0, initial_kinetic = 0.0;
  std::int64_t rebuilds = 0;
};

// Runs the assembly for the physical time of `steps_at_default` steps at the default safety 0.2,
// at `safety` x bound.
LedgerRun run_ledger(bool dissipative, double safety, int steps_at_default) {
  Assembly a = settling_box(dissipative);
  const double dt_c = timestep_bound(a.world, a.laws).dt_critical;
  EngineOptions opt;
  opt.dt = safety * dt_c;
  Engine e(std::move(a.world), a.laws, opt);
  const EnergyLedger start = e.energy();
  LedgerRun out;
  out.initial_kinetic = start.kinetic_translational + start.kinetic_rotational;
  double min_pe = start.gravitational;
  const int steps = int(std::lround(steps_at_default * 0.2 / safety));
  const int every = std::max(1, steps / 400);
  for (int s = 0; s < steps; ++s) {
    e.step();
    if (s % every == every - 1 || s == steps - 1) {
      const EnergyLedger now = e.energy();
      out.max_drift = std::max(out.max_drift, std::abs(now.balance() - start.balance()));
      min_pe = std::min(min_pe, now.gravitational);
      out.dissipated = now.dissipated();
      out.final_kinetic = now.kinetic_translational + now.kinetic_rotational;
    }
  }
  out.potential_drop = start.gravitational - min_pe;
  out.rebuilds = e.rebuilds();
  return out;
}

// Measured (GCC, Release): relative drift max|balance(t) - balance(0)| / PE drop over 4000 steps
// at 0.2 x bound is 8.2e-4; at 0.05 x bound over the same time 4.9e-5 (second order in dt, as
// velocity Verlet's energy error). Tolerance 2e-3 (2.4x margin).
TEST(EnergyLedger, ConservativeSettlingBalances) {
  const LedgerRun r = run_ledger(false, 0.2, 4000);
  std::printf("conservative: drift %.3e J, PE drop %.3e J, relative %.3e, rebuilds %lld\n",
              r.max_drift, r.potential_drop, r.max_drift / r.potential_drop, (long long)r.rebuilds);
  ASSERT_GT(r.potential_drop, 10.0 * r.initial_kinetic) << "the column must actually fall";
  EXPECT_GT(r.rebuilds, 10) << "the particles moved enough to rebuild the list";
  EXPECT_EQ(r.dissipated, 0.0) << "e = 1, frictionless: nothing is dissipated";
  EXPECT_LT(r.max_drift, 2e-3 * r.potential_drop)
      << "velocity Verlet at 0.2 x bound conserves energy";
  // the drift is the integrator's: it falls with dt^2 (1/16 at dt/4; threshold between 1/16
  // and the 1/4 a first-order leak would give)
  const LedgerRun fine = run_ledger(false, 0.05, 4000);
  std::printf("conservative at 0.05: relative %.3e\n", fine.max_drift / fine.potential_drop);
  EXPECT_LT(fine.max_drift / fine.potential_drop, 0.15 * r.max_drift / r.potential_drop);
}

// Measured: 9.3e-3 at 0.2 x bound (4.1e-3 at 0.1, 1.9e-3 at 0.05: first order in dt). The
// dissipation tallies are first-order quadratures of the dissipated work (the dashpot tally is
// eta v_{n+1/2}^2 dt with the half-step velocity the force lags on; the Coulomb and rolling slip
// tallies |S|(|T| - |S|)/k are exact in steady sliding only; the elastic shear and rolling energy
// of a contact's last step is dropped when it opens), so the ledger balances to first order
// rather than to the integrator's second order. Tolerance 2e-2 (2.1x margin). A channel missing
// from the ledger would not shrink with dt: at dt/4 the drift must fall below half.
TEST(EnergyLedger, DissipativeSettlingBalances) {
  const LedgerRun r = run_ledger(true, 0.2, 4000);
  std::printf("dissipative: drift %.3e J, PE drop %.3e J, dissipated %.3e J, relative %.3e\n",
              r.max_drift, r.potential_drop, r.dissipated, r.max_drift / r.potential_drop);
  ASSERT_GT(r.potential_drop, 10.0 * r.initial_kinetic) << "the column must actually fall";
  EXPECT_GT(r.dissipated, 0.1 * r.potential_drop) << "damping and friction took a large share";
  EXPECT_LT(r.max_drift, 2e-2 * r.potential_drop) << "the ledger accounts the dissipation";
  const LedgerRun fine = run_ledger(true, 0.05, 4000);
  std::printf("dissipative at 0.05: relative %.3e\n", fine.max_drift / fine.potential_drop);
  EXPECT_LT(fine.max_drift / fine.potential_drop, 0.5 * r.max_drift / r.potential_drop)
      << "the imbalance is a discretisation error that converges with dt";
}

}  // namespace
}  // namespace ff
