// Restitution and contact duration of binary collisions and wall impacts, vdW off, against the
// closed forms of the linear spring-dashpot (docs/model.md, Eq. 4, 5).
#include <gtest/gtest.h>

#include <cmath>

#include "core/engine/engine.hpp"
#include "core/model/calibration.hpp"
#include "verification/physics/impact.hpp"

namespace ff {
namespace {

struct Measured {
  double restitution, duration, expected_duration;
};

// Runs one impact with ~2000 steps per contact; contact start and end are located by linear
// interpolation of the overlap between steps, so the duration is not quantised by dt.
Measured collide(double r1, double r2, double speed, bool wall) {
  model::Laws laws;
  laws.adhesion = false;
  model::Material steel;
  steel.name = "steel";
  const double tc = test_support::impact_collision_time(steel, r1, r2, wall);
  // start just apart: the approach takes a twentieth of the contact
  World world = test_support::impact_world(steel, r1, r2, speed, wall, 0.05 * speed * tc);
  EngineOptions opt;
  opt.dt = tc / 2000.0;
  Engine e(std::move(world), laws, opt);

  auto overlap = [&] {
    const Particles& p = e.world().particles;
    if (wall) return p.radius[0] - p.x[0].z();
    return p.radius[0] + p.radius[1] - (p.x[1] - p.x[0]).norm();
  };
  auto approach_speed = [&] {
    const Particles& p = e.world().particles;
    if (wall) return -p.v[0].z();
    const Vec3 n = (p.x[1] - p.x[0]).normalized();
    return -(p.v[1] - p.v[0]).dot(n);
  };
  const double v_in = approach_speed();
  double t_start = -1.0, t_end = -1.0;
  double prev = overlap(), prev_t = e.time();
  for (int s = 0; s < 20000 && t_end < 0.0; ++s) {
    e.step();
    const double now = overlap();
    if (t_start < 0.0 && prev <= 0.0 && now > 0.0) t_start = prev_t + (e.time() - prev_t) * (-prev) / (now - prev);
    if (t_start >= 0.0 && prev > 0.0 && now <= 0.0) t_end = prev_t + (e.time() - prev_t) * prev / (prev - now);
    prev = now;
    prev_t = e.time();
  }
  EXPECT_GT(t_end, 0.0) << "contact did not end";
  return {-approach_speed() / v_in, t_end - t_start, tc};
}

class Restitution : public ::testing::TestWithParam<std::tuple<double, double, double, bool>> {};

TEST_P(Restitution, MatchesClosedForm) {
  const auto [r1, r2, speed, wall] = GetParam();
  const Measured m = collide(r1, r2, speed, wall);
  EXPECT_NEAR(m.restitution, 0.6, 0.005 * 0.6) << "e within 0.5%";
  EXPECT_NEAR(m.duration, m.expected_duration, 0.01 * m.expected_duration) << "duration within 1%";
}

INSTANTIATE_TEST_SUITE_P(
    HeadOn, Restitution,
    ::testing::Combine(::testing::Values(10e-6, 75e-6), ::testing::Values(10e-6, 40e-6, 75e-6),
                       ::testing::Values(1e-3, 3e-2, 1.0), ::testing::Values(false)));
INSTANTIATE_TEST_SUITE_P(
    WallImpact, Restitution,
    ::testing::Combine(::testing::Values(10e-6, 40e-6, 75e-6), ::testing::Values(0.0),
                       ::testing::Values(1e-3, 3e-2, 1.0), ::testing::Values(true)));

}  // namespace
}  // namespace ff
