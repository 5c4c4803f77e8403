// The timestep bound (docs/model.md, Eq. 13) against
// frequencies computed here by hand from docs/model.md's formulas: kn = 2 Ec (Ra + Rb), kn = 4 Ec R on
// a wall, ks = kn / (kn/ks), kr = ks Req^2, k_vdW = A Req / (3 z0^3), m_c = ma mb / (ma + mb),
// I = 2/5 m R^2, walls of infinite mass and inertia; pair mixing as in contact_model.cpp mix()
// (moduli in series, arithmetic means of ratios and z0, geometric mean of Hamaker constants).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/engine/engine.hpp"
#include "core/model/calibration.hpp"
#include "verification/test_support.hpp"

namespace ff {
namespace {

using ff::test_support::kPi;
constexpr double kRel = 1e-12;  // pure arithmetic on the same formulas: only rounding differs

double mass_of(double r, double rho) { return 4.0 / 3.0 * kPi * r * r * r * rho; }

// Hand-written mixing (docs/model.md and contact_model.cpp mix()), deliberately not calling the library.
struct Mixed {
  double modulus, stiffness_ratio, hamaker, z0;
};
Mixed mix_by_hand(const model::Material& a, const model::Material& b) {
  return {1.0 / (0.5 / a.modulus + 0.5 / b.modulus),  // 2 Ea Eb / (Ea + Eb): series springs
          0.5 * (a.stiffness_ratio + b.stiffness_ratio), std::sqrt(a.hamaker * b.hamaker),
          0.5 * (a.z0 + b.z0)};
}

using Omegas = std::map<std::string, double>;

// Every mode of one particle pair, by hand.
Omegas pair_omegas(const model::Material& a, double ra, const model::Material& b, double rb) {
  const Mixed m = mix_by_hand(a, b);
  const double ma = mass_of(ra, a.density), mb = mass_of(rb, b.density);
  const double mc = 1.0 / (1.0 / ma + 1.0 / mb);
  const double ia = 0.4 * ma * ra * ra, ib = 0.4 * mb * rb * rb;
  const double req = 1.0 / (1.0 / ra + 1.0 / rb);
  const double kn = 2.0 * m.modulus * (ra + rb);
  const double ks = kn / m.stiffness_ratio;
  const double kr = ks * req * req;
  const double kv = m.hamaker * req / (3.0 * m.z0 * m.z0 * m.z0);
  return {{"normal", std::sqrt(kn / mc)},
          {"tangential_rotation", std::sqrt(ks * (1.0 / mc + ra * ra / ia + rb * rb / ib))},
          {"rolling", std::sqrt(kr * (1.0 / ia + 1.0 / ib))},
          {"vdw", std::sqrt(kv / mc)}};
}

// Every mode of a particle on a wall: Req = R, m_c = m, kn = 4 Ec R, the wall does not rotate.
Omegas wall_omegas(const model::Material& a, double r, const model::Material& wall) {
  const Mixed m = mix_by_hand(a, wall);
  const double mass = mass_of(r, a.density);
  const double inertia = 0.4 * mass * r * r;
  const double kn = 4.0 * m.modulus * r;
  const double ks = kn / m.stiffness_ratio;
  const double kr = ks * r * r;
  const double kv = m.hamaker * r / (3.0 * m.z0 * m.z0 * m.z0);
  return {{"wall_normal", std::sqrt(kn / mass)},
          {"wall_tangential_rotation", std::sqrt(ks * (1.0 / mass + r * r / inertia))},
          {"wall_rolling", std::sqrt(kr / inertia)},
          {"wall_vdw", std::sqrt(kv / mass)}};
}

void take_max(Omegas& into, const Omegas& more) {
  for (const auto& [mode, w] : more) into[mode] = std::max(into[mode], w);
}

const model::ModeBound* find_mode(const model::TimestepBound& b, const std::string& mode) {
  for (const auto& m : b.modes)
    if (m.mode == mode) return &m;
  return nullptr;
}

// The library's bound must list exactly the expected modes, each with omega and dt_c = 2/omega,
// and the minimum over them as dt_critical / controlling.
void expect_matches(const model::TimestepBound& b, const Omegas& expected) {
  ASSERT_EQ(b.modes.size(), expected.size()) << "one entry per active mode";
  double dt_min = std::numeric_limits<double>::infinity();
  for (const auto& [mode, omega] : expected) {
    const model::ModeBound* m = find_mode(b, mode);
    ASSERT_NE(m, nullptr) << "mode " << mode << " missing";
    EXPECT_NEAR(m->omega, omega, kRel * omega) << mode << ": omega by hand";
    EXPECT_NEAR(m->dt_critical, 2.0 / omega, kRel * 2.0 / omega) << mode << ": dt_c = 2/omega";
    EXPECT_FALSE(m->where.empty()) << mode << ": the bound names the pair that sets it";
    dt_min = std::min(dt_min, 2.0 / omega);
  }
  EXPECT_NEAR(b.dt_critical, dt_min, kRel * dt_min) << "dt_critical is the minimum over modes";
  const model::ModeBound* c = find_mode(b, b.controlling);
  ASSERT_NE(c, nullptr) << "controlling names a listed mode";
  // ties (pair vdW and wall vdW of one radius are equal) may pick either; it must be a minimum
  EXPECT_NEAR(c->dt_critical, dt_min, kRel * dt_min) << "controlling mode has the minimum dt_c";
}

model::Material paper_material(const std::string& name) {
  model::Material m;
  m.name = name;
  return m;
}

TEST(TimestepBound, SingleSpeciesOneRadius) {
  const model::Material p = paper_material("fines");
  const model::Material wall = paper_material("steel");
  const double r = 10e-6;
  const model::Laws all;
  const auto b = model::timestep_bound(all, {{"fines", p, r, r}}, {wall});
  Omegas expected = pair_omegas(p, r, p, r);
  take_max(expected, wall_omegas(p, r, wall));
  expect_matches(b, expected);

  // The same numbers written out for equal spheres (m_c = m/2, R^2/I = 5/(2m), Req = R/2), so a
  // slip in the generic helpers above would show up too.
  const double m = mass_of(r, p.density), kn = 4.0 * p.modulus * r, ks = kn / 2.0;
  EXPECT_NEAR(find_mode(b, "normal")->omega, std::sqrt(2.0 * kn / m),
              kRel * (std::sqrt(2.0 * kn / m)));
  EXPECT_NEAR(find_mode(b, "tangential_rotation")->omega, std::sqrt(7.0 * ks / m),
              kRel * (std::sqrt(7.0 * ks / m)));
  EXPECT_NEAR(find_mode(b, "rolling")->omega, std::sqrt(1.25 * ks / m),
              kRel * (std::sqrt(1.25 * ks / m)));
  EXPECT_NEAR(find_mode(b, "wall_normal")->omega, std::sqrt(kn / m), kRel * (std::sqrt(kn / m)));
  EXPECT_NEAR(find_mode(b, "wall_tangential_rotation")->omega, std::sqrt(3.5 * ks / m),
              kRel * (std::sqrt(3.5 * ks / m)));
  EXPECT_NEAR(find_mode(b, "wall_rolling")->omega, std::sqrt(2.5 * ks / m),
              kRel * (std::sqrt(2.5 * ks / m)));
  // pair and wall vdW have the same frequency for one radius: A R/(3 z0^3 m) in both cases
  EXPECT_NEAR(find_mode(b, "vdw")->omega, find_mode(b, "wall_vdw")->omega,
              kRel * (find_mode(b, "wall_vdw")->omega));
}

TEST(TimestepBound, SlotsSwitchModesOff) {
  const model::Material p = paper_material("fines");
  const double r = 10e-6;
  model::Laws laws;
  laws.rolling = false;
  laws.adhesion = false;
  const auto b = model::timestep_bound(laws, {{"fines", p, r, r}}, {p});
  Omegas expected = pair_omegas(p, r, p, r);
  take_max(expected, wall_omegas(p, r, p));
  for (const char* off : {"rolling", "vdw", "wall_rolling", "wall_vdw"}) expected.erase(off);
  expect_matches(b, expected);
  // No walls: only the pair modes.
  const auto no_walls = model::timestep_bound(laws, {{"fines", p, r, r}}, {});
  EXPECT_EQ(no_walls.modes.size(), 2u) << "normal and tangential_rotation only";
  model::Laws none{false, false, false, false};
  EXPECT_THROW(model::timestep_bound(none, {{"fines", p, r, r}}, {p}), std::invalid_argument)
      << "no active law has no bound";
}

// Two species of different radius and material, two wall materials: every mode is the
// stiffest over the pairs AA, AB, BB and A/B on each wall material.
TEST(TimestepBound, TwoSpeciesMixingAndWalls) {
  model::Material a = paper_material("alpha");
  model::Material b = paper_material("beta");
  b.density = 3000.0;
  b.modulus = 30e6;
  b.stiffness_ratio = 2.5;
  b.hamaker = 0.9e-19;
  b.z0 = 0.5e-9;
  b.restitution = 0.3;  // restitution does not enter the bound
  model::Material w1 = paper_material("steel");
  w1.modulus = 50e6;
  w1.stiffness_ratio = 1.5;
  w1.hamaker = 2.0e-19;
  w1.z0 = 1.0e-9;
  model::Material w2 = paper_material("glass");
  w2.modulus = 5e6;
  const double ra = 8e-6, rb = 15e-6;

  const auto bound =
      model::timestep_bound(model::Laws{}, {{"alpha", a, ra, ra}, {"beta", b, rb, rb}}, {w1, w2});
  Omegas expected;
  take_max(expected, pair_omegas(a, ra, a, ra));
  take_max(expected, pair_omegas(a, ra, b, rb));
  take_max(expected, pair_omegas(b, rb, b, rb));
  for (const auto& w : {w1, w2}) {
    take_max(expected, wall_omegas(a, ra, w));
    take_max(expected, wall_omegas(b, rb, w));
  }
  expect_matches(bound, expected);

  // The mixed normal stiffness of the AB pair is 2 E* (Ra + Rb) with E* = 2 Ea Eb/(Ea + Eb) =
  // 15 MPa here: check one mixed number in full so series mixing (not mean) is pinned down.
  const double mc = 1.0 / (1.0 / mass_of(ra, a.density) + 1.0 / mass_of(rb, b.density));
  const double kn_ab = 2.0 * 15e6 * (ra + rb);
  EXPECT_NEAR(pair_omegas(a, ra, b, rb).at("normal"), std::sqrt(kn_ab / mc),
              kRel * (std::sqrt(kn_ab / mc)));

  // The vdW mode: which pair is stiffest is decided by hand; the bound must name it.
  const double v_aa = pair_omegas(a, ra, a, ra).at("vdw"),
               v_ab = pair_omegas(a, ra, b, rb).at("vdw"),
               v_bb = pair_omegas(b, rb, b, rb).at("vdw");
  const std::string where = find_mode(bound, "vdw")->where;
  if (v_aa >= v_ab && v_aa >= v_bb) {
    EXPECT_EQ(where.find("beta"), std::string::npos) << where;
  } else if (v_bb >= v_ab) {
    EXPECT_EQ(where.find("alpha"), std::string::npos) << where;
  } else {
    EXPECT_NE(where.find("alpha"), std::string::npos) << where;
    EXPECT_NE(where.find("beta"), std::string::npos) << where;
  }
}

// With radius ranges the bound must be at least as strict as any particular pair of radii the
// ranges allow: sampled at random, no pair or wall contact may have a higher omega in any mode.
TEST(TimestepBound, RadiusRangesCoverEveryPair) {
  model::Material a = paper_material("fine");
  model::Material b = paper_material("coarse");
  b.density = 2500.0;
  b.modulus = 20e6;
  b.z0 = 1.0e-9;
  model::Material w = paper_material("wall");
  w.modulus = 40e6;
  const double a_lo = 3e-6, a_hi = 12e-6, b_lo = 20e-6, b_hi = 80e-6;
  const auto bound = model::timestep_bound(
      model::Laws{}, {{"fine", a, a_lo, a_hi}, {"coarse", b, b_lo, b_hi}}, {w});
  ASSERT_EQ(bound.modes.size(), 8u);

  std::mt19937_64 rng(20190601);
  auto in = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  Omegas worst;
  for (int k = 0; k < 4000; ++k) {
    const double r1 = in(a_lo, a_hi), r2 = in(a_lo, a_hi), r3 = in(b_lo, b_hi), r4 = in(b_lo, b_hi);
    Omegas sample;
    take_max(sample, pair_omegas(a, r1, a, r2));
    take_max(sample, pair_omegas(a, r1, b, r3));
    take_max(sample, pair_omegas(b, r3, b, r4));
    take_max(sample, wall_omegas(a, r1, w));
    take_max(sample, wall_omegas(b, r3, w));
    take_max(worst, sample);
  }
  // the range endpoints too (the stiffest pairs of these monotone laws sit at corners)
  for (double r1 : {a_lo, a_hi})
    for (double r3 : {b_lo, b_hi}) {
      take_max(worst, pair_omegas(a, r1, a, a_lo));
      take_max(worst, pair_omegas(a, r1, a, a_hi));
      take_max(worst, pair_omegas(a, r1, b, r3));
      take_max(worst, pair_omegas(b, r3, b, b_lo));
      take_max(worst, pair_omegas(b, r3, b, b_hi));
      take_max(worst, wall_omegas(a, r1, w));
      take_max(worst, wall_omegas(b, r3, w));
    }
  for (const auto& [mode, omega] : worst) {
    const model::ModeBound* m = find_mode(bound, mode);
    ASSERT_NE(m, nullptr) << mode;
    EXPECT_GE(m->omega, omega * (1.0 - kRel)) << mode << ": a pair in the ranges is stiffer";
    EXPECT_LE(m->dt_critical, 2.0 / omega * (1.0 + kRel)) << mode;
  }
  // ... and the bound is not looser than needed: it is attained by some pair in the ranges
  // (the corners are sampled above), so it equals the worst case within rounding.
  for (const auto& m : bound.modes)
    EXPECT_NEAR(m.omega, worst.at(m.mode), 1e-9 * m.omega) << m.mode << ": bound attained in range";
}

// With E_c = 10 MPa and d = 20 um the bound is of order 1e-7 s and dt of order 1e-8 s.
TEST(TimestepBound, PaperDefaultsOrderOfMagnitude) {
  const model::Material p = paper_material("fines");
  const auto b = model::timestep_bound(model::Laws{}, {{"fines", p, 10e-6, 10e-6}}, {p});
  EXPECT_GT(b.dt_critical, 1e-7) << "order 1e-7 s: " << b.dt_critical;
  EXPECT_LT(b.dt_critical, 1e-6) << "order 1e-7 s: " << b.dt_critical;
  const double dt = 0.2 * b.dt_critical;  // the default safety factor
  EXPECT_GT(dt, 1e-8);
  EXPECT_LT(dt, 1e-7);
  // For these parameters the vdW stiffness A Req/(3 z0^3) (777 N/m for the pair) exceeds
  // kn = 400 N/m, so vdW sets the bound.
  EXPECT_TRUE(b.controlling == "vdw" || b.controlling == "wall_vdw") << b.controlling;
}

World two_particles_on_floor(bool floor_adhesion) {
  World w;
  w.gravity = Vec3(0, 0, -9.81);
  w.species = {paper_material("fines")};
  w.wall_materials = {paper_material("steel")};
  Wall floor;
  floor.name = "floor";
  floor.adhesion = floor_adhesion;
  w.walls.push_back(floor);
  w.box.lo = Vec3(-1e-3, -1e-3, 0);
  w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
  w.particles.add(0, 0, 10e-6, 5500.0, Vec3(0, 0, 10e-6), Vec3::Zero(), Vec3::Zero());
  w.particles.add(1, 0, 10e-6, 5500.0, Vec3(30e-6, 0, 10e-6), Vec3::Zero(), Vec3::Zero());
  return w;
}

TEST(TimestepBound, EngineUsesWorldAndWallAdhesion) {
  const model::Laws laws;
  const auto with = timestep_bound(two_particles_on_floor(true), laws);
  const auto without = timestep_bound(two_particles_on_floor(false), laws);
  EXPECT_NE(find_mode(with, "wall_vdw"), nullptr);
  EXPECT_EQ(find_mode(without, "wall_vdw"), nullptr) << "a non-adhesive wall has no vdW mode";
  const model::Material p = paper_material("fines");
  Omegas expected = pair_omegas(p, 10e-6, p, 10e-6);
  take_max(expected, wall_omegas(p, 10e-6, p));
  expect_matches(with, expected);
}

TEST(TimestepBound, EngineRefusesTimestepAboveBound) {
  const model::Laws laws;
  const double dt_c = timestep_bound(two_particles_on_floor(true), laws).dt_critical;
  EngineOptions opt;
  opt.dt = 1.01 * dt_c;
  try {
    Engine e(two_particles_on_floor(true), laws, opt);
    FAIL() << "dt above the bound was accepted";
  } catch (const std::invalid_argument& ex) {
    const std::string msg = ex.what();
    std::ostringstream bound;
    bound << dt_c;  // the engine streams the bound with the default format
    EXPECT_NE(msg.find("timestep"), std::string::npos) << msg;
    EXPECT_NE(msg.find(bound.str()), std::string::npos) << "message names the bound: " << msg;
  }
  opt.force_timestep = true;
  EXPECT_NO_THROW(Engine(two_particles_on_floor(true), laws, opt)) << "forced dt is accepted";
  Engine forced(two_particles_on_floor(true), laws, opt);
  EXPECT_DOUBLE_EQ(forced.dt(), 1.01 * dt_c);
  EXPECT_NEAR(forced.bound().dt_critical, dt_c, kRel * dt_c);

  opt.force_timestep = false;
  opt.dt = 0.99 * dt_c;
  EXPECT_NO_THROW(Engine(two_particles_on_floor(true), laws, opt)) << "dt below the bound runs";
  opt.dt = 0.0;
  EXPECT_THROW(Engine(two_particles_on_floor(true), laws, opt), std::invalid_argument);
}

}  // namespace
}  // namespace ff
