#pragma once
// The head-on impact the restitution and timestep-convergence suites share: two spheres on the x
// axis approaching each other at `speed` (or one falling onto the floor plane z = 0 at `speed`),
// no gravity, one material for the spheres and the floor.
#include <cmath>

#include "core/model/calibration.hpp"
#include "core/world/world.hpp"

namespace ff::test_support {

// The contact's duration tc (Eq. 5) for the pair r1, r2, or for r1 on the floor (`wall`).
inline double impact_collision_time(const model::Material& m, double r1, double r2, bool wall) {
  const double m1 = 4.0 / 3.0 * M_PI * r1 * r1 * r1 * m.density;
  const double m2 = 4.0 / 3.0 * M_PI * r2 * r2 * r2 * m.density;
  const model::MixedMaterial mix = model::mix(m, m);
  const model::ContactCoefficients c = wall ? model::wall_coefficients(mix, r1, m1)
                                            : model::pair_coefficients(mix, r1, r2, m1, m2);
  const double mc = wall ? m1 : m1 * m2 / (m1 + m2);
  return model::collision_time(c.kn, mc, mix.beta);
}

// The two bodies `gap` apart, surface to surface: particle 0 (r1) and 1 (r2) at closing speed
// `speed` along x, or particle 0 falling onto the floor.
inline World impact_world(const model::Material& m, double r1, double r2, double speed, bool wall, double gap) {
  World w;
  w.gravity = Vec3::Zero();
  w.species = {m};
  w.wall_materials = {m};
  w.box.lo = Vec3(-1, -1, -1);
  w.box.hi = Vec3(1, 1, 1);
  if (wall) {
    Wall floor;
    floor.name = "floor";
    floor.point = Vec3::Zero();
    floor.normal = Vec3::UnitZ();
    w.walls.push_back(floor);
    w.particles.add(0, 0, r1, m.density, Vec3(0, 0, r1 + gap), Vec3(0, 0, -speed), Vec3::Zero());
  } else {
    w.particles.add(0, 0, r1, m.density, Vec3(0, 0, 0), Vec3(0.5 * speed, 0, 0), Vec3::Zero());
    w.particles.add(1, 0, r2, m.density, Vec3(r1 + r2 + gap, 0, 0), Vec3(-0.5 * speed, 0, 0), Vec3::Zero());
  }
  return w;
}

}  // namespace ff::test_support
