// Restitution against dt: binary and wall impacts (vdW off) swept over the phase of contact
// onset relative to the step, at 10, 20, 40 and 80 steps per contact (the default safety 0.2
// gives about 10-15). The dashpot sees the half-step velocity, so e's error is first order in
// dt: its mean over the phases and its spread must halve when dt halves, and stay inside the
// bounds stated below (docs/model.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/engine/engine.hpp"
#include "core/model/calibration.hpp"
#include "verification/physics/impact.hpp"

namespace ff {
namespace {

constexpr int kPhases = 16;  // onset phases k / 16 of a step

struct Impact {
  bool wall;
  double restitution;
};

// e of one impact at dt = tc / steps_per_contact, the contact starting `phase` (in [0, 1)) of a
// step after a step boundary. Bodies approach at 0.03 m/s with no force before contact, so the
// onset phase is set exactly by the initial gap.
double restitution(const Impact& impact, int steps_per_contact, double phase) {
  const double r1 = 40e-6, r2 = 25e-6, speed = 0.03;
  model::Material m;
  m.name = "steel";
  m.restitution = impact.restitution;
  const double tc = test_support::impact_collision_time(m, r1, r2, impact.wall);
  const double dt = tc / steps_per_contact;
  const double gap = speed * dt * (3.0 + phase);  // contact begins 3 + phase steps in
  World w = test_support::impact_world(m, r1, r2, speed, impact.wall, gap);
  model::Laws laws;
  laws.adhesion = false;
  EngineOptions opt;
  opt.dt = dt;
  Engine e(std::move(w), laws, opt);
  auto approach = [&] {
    const Particles& p = e.world().particles;
    return impact.wall ? -p.v[0].z() : -(p.v[1] - p.v[0]).x();
  };
  auto overlap = [&] {
    const Particles& p = e.world().particles;
    return impact.wall ? p.radius[0] - p.x[0].z() : p.radius[0] + p.radius[1] - (p.x[1] - p.x[0]).norm();
  };
  bool touched = false;
  for (int s = 0; s < 40 * steps_per_contact; ++s) {
    e.step();
    if (overlap() > 0.0) touched = true;
    else if (touched) return -approach() / speed;  // separated: the velocity is final
  }
  ADD_FAILURE() << "the contact did not end";
  return std::nan("");
}

struct PhaseSweep {
  double mean_error, spread;  // relative: mean of e / e_target - 1 over the phases; max - min
};

PhaseSweep sweep(const Impact& impact, int steps_per_contact) {
  std::vector<double> err;
  for (int k = 0; k < kPhases; ++k)
    err.push_back(restitution(impact, steps_per_contact, (k + 0.5) / kPhases) / impact.restitution - 1.0);
  double mean = 0.0;
  for (double x : err) mean += x;
  mean /= err.size();
  const auto [lo, hi] = std::minmax_element(err.begin(), err.end());
  return {mean, *hi - *lo};
}

class TimestepConvergence : public ::testing::TestWithParam<Impact> {};

// Bounds (relative error of e x steps per contact N, i.e. per unit dt / tc), stated from the
// measurement printed below (2026-12-17) with a margin. Measured N x |mean error|: 1.51-1.62 at
// e = 0.2, 0.09-0.15 at e = 0.6; N x spread: 3.17-3.25 at e = 0.2, 1.05-1.29 at e = 0.6 (pairs
// and walls alike: the linear law is the same in units of tc). Asserted: |mean| <= 1.8 / N and
// spread <= 3.6 / N at e = 0.2, |mean| <= 0.17 / N and spread <= 1.45 / N at e = 0.6.
// First order: from 20 steps per contact on, each halving of dt divides the mean error by 1.6
// to 2.5 (measured 1.87-2.10); from 10 to 20 it must fall (at e = 0.6 by only 1.27: not yet
// asymptotic); the spread at most 0.6 x its value per halving (measured 0.45-0.51).
TEST_P(TimestepConvergence, RestitutionErrorIsFirstOrderInDt) {
  const Impact impact = GetParam();
  const double mean_bound = impact.restitution < 0.4 ? 1.8 : 0.17;
  const double spread_bound = impact.restitution < 0.4 ? 3.6 : 1.45;
  std::vector<PhaseSweep> at;
  const std::vector<int> steps = {10, 20, 40, 80};
  for (int n : steps) {
    at.push_back(sweep(impact, n));
    std::printf("[ measured ] %s e = %.1f, %2d steps per contact: mean error %+.4f%%, spread %.4f%%\n",
                impact.wall ? "wall" : "pair", impact.restitution, n, 100 * at.back().mean_error,
                100 * at.back().spread);
  }
  for (std::size_t k = 0; k < steps.size(); ++k) {
    EXPECT_LE(std::abs(at[k].mean_error), mean_bound / steps[k]) << steps[k] << " steps per contact";
    EXPECT_LE(at[k].spread, spread_bound / steps[k]) << steps[k] << " steps per contact";
  }
  for (std::size_t k = 0; k + 1 < steps.size(); ++k) {
    const double ratio = at[k].mean_error / at[k + 1].mean_error;
    EXPECT_GE(ratio, steps[k] >= 20 ? 1.6 : 1.1) << steps[k] << " -> " << steps[k + 1] << " steps per contact";
    EXPECT_LE(ratio, 2.5) << steps[k] << " -> " << steps[k + 1] << " steps per contact";
    EXPECT_LE(at[k + 1].spread, 0.6 * at[k].spread + 1e-6) << steps[k] << " -> " << steps[k + 1];
  }
}

INSTANTIATE_TEST_SUITE_P(Impacts, TimestepConvergence,
                         ::testing::Values(Impact{false, 0.2}, Impact{false, 0.6}, Impact{true, 0.2},
                                           Impact{true, 0.6}),
                         [](const auto& info) {
                           return std::string(info.param.wall ? "Wall" : "Pair") +
                                  (info.param.restitution < 0.4 ? "E02" : "E06");
                         });

}  // namespace
}  // namespace ff
