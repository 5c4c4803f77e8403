// The wall-adhesion calibration (docs/model.md, Eq. 9-12; docs/study.md Case 3(a))
// and the linear spring-dashpot closed forms (Eq. 4, 5).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/engine/engine.hpp"
#include "core/model/calibration.hpp"
#include "verification/test_support.hpp"

namespace ff {
namespace {

using ff::test_support::kPi;
constexpr double kA = 1.6e-19, kRho = 5500.0, kG = 9.81;

double mass_of(double r) { return 4.0 / 3.0 * kPi * r * r * r * kRho; }
// Eq. 9-11 by hand: well depth at a wall (Req = r, zmax = r/4) and the work of gravity over zmax.
double well_by_hand(double r, double z0) {
  return kA * r / (12.0 * z0) + kA * r / 6.0 * (1.0 / z0 - 4.0 / r);
}
double gravity_work_by_hand(double r) { return mass_of(r) * kG * r / 4.0; }

// ---------------------------------------------------------------------------------------------
// Eq. 12 and its inverse.

TEST(Calibration, CutoffFromRadiusPaperValue) {
  const double z0 = model::cutoff_from_radius(10e-6, kA, kRho, kG);
  // Eq. 12 with the default materials gives z0 = 0.708 nm (paper 0.71 nm)
  EXPECT_NEAR(z0, 0.708e-9, 0.005e-9);
  const double r = 10e-6;
  const double by_hand = 3.0 * kA * r / (4.0 * kPi * kRho * kG * std::pow(r, 4) + 8.0 * kA);
  EXPECT_NEAR(z0, by_hand, 1e-12 * by_hand) << "Eq. 12 as printed";
  // at that z0 the well depth equals the work of gravity exactly (Eq. 12 is that equality)
  EXPECT_NEAR(well_by_hand(r, z0), gravity_work_by_hand(r), 1e-9 * gravity_work_by_hand(r));
}

TEST(Calibration, CriticalRadiusInvertsEq12) {
  const double z0 = model::cutoff_from_radius(10e-6, kA, kRho, kG);
  EXPECT_NEAR(model::critical_radius_from_cutoff(z0, kA, kRho, kG), 10e-6, 1e-9 * 10e-6);
  for (double z : {0.5e-9, 0.7e-9, 1.0e-9}) {
    const double rc = model::critical_radius_from_cutoff(z, kA, kRho, kG);
    EXPECT_NEAR(model::cutoff_from_radius(rc, kA, kRho, kG), z, 1e-9 * z) << "round trip at " << z;
    // the larger root: just below it the particle adheres (well > work), just above it escapes
    EXPECT_GT(well_by_hand(0.99 * rc, z), gravity_work_by_hand(0.99 * rc));
    EXPECT_LT(well_by_hand(1.01 * rc, z), gravity_work_by_hand(1.01 * rc));
  }
  // Smaller z0 deepens the well (A r/(4 z0)): larger particles adhere.
  EXPECT_GT(model::critical_radius_from_cutoff(0.5e-9, kA, kRho, kG),
            model::critical_radius_from_cutoff(1.0e-9, kA, kRho, kG));
}

TEST(Calibration, CriticalRadiusThrowsWhenNothingAdheres) {
  // f(r) = 4 pi rho g z0 r^4 - 3 A r + 8 A z0 has its minimum A (8 z0 - 9/4 r_m) > 0 for a large
  // z0 (here 1 um: r_m = 0.56 um < 8 z0 / 2.25): no radius adheres.
  EXPECT_THROW(model::critical_radius_from_cutoff(1e-6, kA, kRho, kG), std::invalid_argument);
  EXPECT_NO_THROW(model::critical_radius_from_cutoff(0.7e-9, kA, kRho, kG));
}

TEST(Calibration, GravityWorkOverRange) {
  for (double r : {5e-6, 10e-6, 40e-6})
    EXPECT_NEAR(model::gravity_work_over_range(r, kRho, kG), gravity_work_by_hand(r),
                1e-12 * gravity_work_by_hand(r))
        << "(4/3) pi r^3 rho g r/4";
}

// ---------------------------------------------------------------------------------------------
// The escape test (docs/study.md Case 3(a)): one particle at zero gap on a plane wall, gravity off,
// launched away from it with kinetic energy W_g(r). It escapes (passes zmax = r/4, beyond which
// nothing acts, moving away) iff W_g(r) exceeds the well depth, i.e. iff r > r_crit(z0).
//
// The timestep: the ramp is stiff (k = A r/(6 z0^3), ~800 N/m for r = 10 um) but a particle near
// the critical energy crawls out to zmax in ~0.04 s, 1e7 steps at a ramp-resolving dt. So the
// run uses a piecewise-constant dt: dt = c sqrt(m / k_loc(z)) with k_loc(z) = A r/(3 max(z,z0)^3)
// the local |dF/dz| (the vdW law's Lipschitz constant at and beyond z; on the ramp 2 k_ramp),
// rounded down to a power of two times the ramp's dt. When the gap moves into another band the
// Engine is rebuilt from the current World (positions, velocities, time): velocity Verlet
// restarts exactly from a full step (the constructor evaluates the forces). dt is above the
// Engine's global bound far out, so force_timestep is set; at zero gap there is no overlap, so the
// overlap check passes.

struct Escape {
  bool escaped = false;
  bool returned = false;  // came back to the wall (gap <= 0)
  double max_gap = 0.0;
  long steps = 0;
  int engines = 0;
};

constexpr double kC = 0.02;  // dt = kC / omega_loc

Escape launch(double r, double z0, bool follow_return) {
  model::Material mat;
  mat.name = "fines";
  mat.z0 = z0;
  mat.hamaker = kA;
  mat.density = kRho;
  World w;
  w.gravity = Vec3::Zero();
  w.species = {mat};
  w.wall_materials = {mat};
  w.box.lo = Vec3(-1e-3, -1e-3, -1e-3);
  w.box.hi = Vec3(1e-3, 1e-3, 1e-3);
  Wall floor;
  floor.name = "bed";
  floor.adhesion = true;
  w.walls.push_back(floor);
  const double m = mass_of(r);
  const double v0 = std::sqrt(2.0 * model::gravity_work_over_range(r, kRho, kG) / m);
  w.particles.add(0, 0, r, kRho, Vec3(0, 0, r), Vec3(0, 0, v0), Vec3::Zero());
  const model::Laws laws;  // all laws on (the mechanical ones only act in overlap)
  const double zmax = model::vdw_range(r);

  auto dt_at = [&](double gap) {
    const double z = std::max(gap, z0);
    return kC * std::sqrt(m * 3.0 * z * z * z / (kA * r));
  };
  const double dt0 = dt_at(0.0);
  auto level_at = [&](double gap) { return int(std::floor(std::log2(dt_at(gap) / dt0))); };

  Escape out;
  int level = level_at(0.0);
  auto make = [&](World world) {
    EngineOptions opt;
    opt.dt = dt0 * std::ldexp(1.0, level);
    opt.force_timestep = true;
    ++out.engines;
    return Engine(std::move(world), laws, opt);
  };
  Engine e = make(std::move(w));
  for (long s = 0; s < 200000; ++s) {
    e.step();
    ++out.steps;
    const double gap = e.world().particles.x[0].z() - r;
    const double vz = e.world().particles.v[0].z();
    out.max_gap = std::max(out.max_gap, gap);
    if (gap > zmax && vz > 0.0) {
      // beyond zmax nothing acts: the particle must keep its velocity
      e.run(20);
      EXPECT_EQ(e.world().particles.v[0].z(), vz) << "no force beyond zmax";
      out.escaped = true;
      return out;
    }
    if (vz < 0.0 && !follow_return) return out;  // turned back inside the range: captured
    if (gap <= 0.0) {
      out.returned = true;
      return out;
    }
    if (level_at(gap) != level) {
      level = level_at(gap);
      e = make(e.world());
    }
  }
  ADD_FAILURE() << "neither escaped nor turned back within the step budget";
  return out;
}

TEST(EscapeTest, CriticalRadiusByBisectionMatchesEq12) {
  const double z0 = 0.7e-9;
  const double analytic = model::critical_radius_from_cutoff(z0, kA, kRho, kG);
  double lo = 5e-6, hi = 20e-6;
  ASSERT_FALSE(launch(lo, z0, false).escaped) << "5 um is captured";
  ASSERT_TRUE(launch(hi, z0, false).escaped) << "20 um escapes";
  long steps = 0;
  for (int i = 0; i < 12; ++i) {
    const double mid = 0.5 * (lo + hi);
    const Escape run = launch(mid, z0, false);
    steps += run.steps;
    (run.escaped ? hi : lo) = mid;
  }
  const double simulated = 0.5 * (lo + hi);
  std::printf("critical radius: simulated %.5f um, Eq. 12 %.5f um (%+.3f%%), %ld steps\n",
              simulated * 1e6, analytic * 1e6, 100.0 * (simulated / analytic - 1.0), steps);
  // docs/study.md Case 3(a): the simulated critical radius must match the analytic one (2%)
  EXPECT_NEAR(simulated, analytic, 0.02 * analytic);
}

TEST(EscapeTest, BelowCriticalIsCapturedAboveEscapes) {
  const double z0 = 0.7e-9;
  const double rc = model::critical_radius_from_cutoff(z0, kA, kRho, kG);
  const Escape small = launch(0.9 * rc, z0, true);
  EXPECT_FALSE(small.escaped);
  EXPECT_TRUE(small.returned) << "0.9 r_crit falls back to the wall";
  EXPECT_LT(small.max_gap, model::vdw_range(0.9 * rc)) << "it turned inside the range";
  EXPECT_GT(small.engines, 2) << "the dt schedule was exercised both ways";
  const Escape large = launch(1.1 * rc, z0, true);
  EXPECT_TRUE(large.escaped) << "1.1 r_crit leaves the range moving away";
}

// The turning point of a captured particle is an energy statement too: from W_g = well depth
// minus the potential left at the turning gap z_t > z0, A r/6 (1/z_t - 1/zmax) = E_well - W_g.
TEST(EscapeTest, TurningPointMatchesThePotential) {
  const double z0 = 0.7e-9, r = 8e-6;
  const Escape run = launch(r, z0, false);
  ASSERT_FALSE(run.escaped);
  const double residual = well_by_hand(r, z0) - gravity_work_by_hand(r);
  const double zmax = r / 4.0;
  const double z_turn = 1.0 / (residual / (kA * r / 6.0) + 1.0 / zmax);
  ASSERT_GT(z_turn, z0);
  std::printf("turning gap: simulated %.5e m, potential %.5e m (%+.3f%%)\n", run.max_gap, z_turn,
              100.0 * (run.max_gap / z_turn - 1.0));
  // the largest gap reached is the turning point (the particle is nearly at rest there, so the
  // step it is sampled at hardly matters); measured within 0.001%, tolerance 0.1% for the
  // integration error of the dt schedule
  EXPECT_NEAR(run.max_gap, z_turn, 1e-3 * z_turn);
}

// ---------------------------------------------------------------------------------------------
// Eq. 4, 5 closed forms: beta(e) and back, and the contact duration pi / omega_d with
// omega_d = omega_0 sqrt(1 - beta^2); over it a damped oscillator's amplitude decays by
// exp(-beta omega_0 t_c), which must be e.

TEST(Calibration, RestitutionAndCollisionTimeRoundTrip) {
  const double k = 400.0, m = 1.15e-11;  // the 10 um pair of the default materials
  for (double e : {0.3, 0.6, 0.9}) {
    const double l = std::log(e);
    const double beta = -l / std::sqrt(l * l + kPi * kPi);
    EXPECT_NEAR(model::damping_ratio(e), beta, 1e-14) << e;
    EXPECT_NEAR(model::restitution_from_damping_ratio(beta), e, 1e-12 * e) << "round trip " << e;
    const double omega0 = std::sqrt(k / m);
    const double tc = model::collision_time(k, m, beta);
    EXPECT_NEAR(tc, kPi / (omega0 * std::sqrt(1.0 - beta * beta)), 1e-12 * tc);
    EXPECT_NEAR(std::exp(-beta * omega0 * tc), e, 1e-12 * e) << "decay over the contact is e";
  }
  // docs/model.md gives 0.1604 (truncated; the value is 0.16049): agree to four digits
  EXPECT_NEAR(model::damping_ratio(0.6), 0.1604, 1e-4) << "0.1604 for e = 0.6";
  EXPECT_NEAR(model::collision_time(k, m, 0.0), kPi * std::sqrt(m / k),
              1e-12 * kPi * std::sqrt(m / k))
      << "undamped";
}

}  // namespace
}  // namespace ff
