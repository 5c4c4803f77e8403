// Wall geometry against closed forms: the distance from a wall's surface to a point and the
// normal towards it, for the plane, the box (faces, edges, corners, inside) and the open
// cylinder, and the prescribed motion (pose and its analytic velocity).
#include <gtest/gtest.h>

#include <cmath>

#include "core/world/walls.hpp"

namespace ff {
namespace {

constexpr double kTol = 1e-15;  // a few flops of exact arithmetic on O(1e-4) m

Wall blade() {
  Wall w;
  w.type = WallType::Box;
  w.center = Vec3(1e-3, 0.5e-3, 2e-3);
  w.half_extents = Vec3(50e-6, 1e-3, 1.7e-3);
  return w;
}

void expect_distance(const Wall& w, const Vec3& p, double t, double distance, const Vec3& normal) {
  Vec3 n;
  double d = 0.0;
  ASSERT_TRUE(w.surface_distance(p, t, n, d));
  EXPECT_NEAR(d, distance, kTol);
  EXPECT_NEAR((n - normal).norm(), 0.0, 1e-12) << n.transpose();
}

TEST(Walls, PlaneIsSignedDistanceAlongItsNormal) {
  Wall w;
  w.point = Vec3(0, 0, 1e-4);
  w.normal = Vec3(0, 0, 1);
  expect_distance(w, Vec3(3e-4, -2e-4, 1.5e-4), 0.0, 0.5e-4, Vec3::UnitZ());
  expect_distance(w, Vec3(0, 0, 0.9e-4), 0.0, -0.1e-4, Vec3::UnitZ());  // behind: negative
}

TEST(Walls, BoxFacesEdgesCornersAndInside) {
  const Wall w = blade();
  // in front of the +x face
  expect_distance(w, Vec3(1e-3 + 50e-6 + 20e-6, 0.5e-3, 1e-3), 0.0, 20e-6, Vec3::UnitX());
  // below the bottom face (the gap under the blade)
  expect_distance(w, Vec3(1e-3, 0.5e-3, 2e-3 - 1.7e-3 - 30e-6), 0.0, 30e-6, -Vec3::UnitZ());
  // off the bottom +x edge at 45 degrees: distance sqrt(2) * 10 um
  const Vec3 edge(1e-3 + 50e-6, 0.5e-3, 0.3e-3);
  expect_distance(w, edge + Vec3(10e-6, 0, -10e-6), 0.0, std::sqrt(2.0) * 10e-6,
                  Vec3(1, 0, -1).normalized());
  // off a corner
  const Vec3 corner(1e-3 + 50e-6, 0.5e-3 + 1e-3, 0.3e-3);
  expect_distance(w, corner + Vec3(3e-6, 4e-6, -12e-6), 0.0, 13e-6, Vec3(3, 4, -12) / 13.0);
  // inside, nearest the +x face: negative distance through that face
  expect_distance(w, Vec3(1e-3 + 40e-6, 0.5e-3, 2e-3), 0.0, -10e-6, Vec3::UnitX());
}

// A rounded box is its core box (smaller by the radius) grown by the radius: flat faces where they
// were, quarter cylinders along the edges.
TEST(Walls, RoundedBoxEdgeIsAQuarterCylinder) {
  Wall w = blade();
  w.edge_radius = 20e-6;
  const double front = 1e-3 + 50e-6, bottom = 2e-3 - 1.7e-3;
  // the faces stay where they are
  expect_distance(w, Vec3(front + 20e-6, 0.5e-3, 1e-3), 0.0, 20e-6, Vec3::UnitX());
  expect_distance(w, Vec3(1e-3, 0.5e-3, bottom - 30e-6), 0.0, 30e-6, -Vec3::UnitZ());
  // off the bottom +x edge at 45 degrees: from the edge's axis, sqrt(2) x (10 + 20) um, less the radius
  const Vec3 axis(front - 20e-6, 0.5e-3, bottom + 20e-6);
  expect_distance(w, Vec3(front + 10e-6, 0.5e-3, bottom - 10e-6), 0.0, std::sqrt(2.0) * 30e-6 - 20e-6,
                  Vec3(1, 0, -1).normalized());
  // just below where the square edge was: the rounding has taken the corner away (12.0 um, not 5)
  const Vec3 below(front, 0.5e-3, bottom - 5e-6);
  expect_distance(w, below, 0.0, (below - axis).norm() - 20e-6, (below - axis).normalized());
  // inside, 10 um behind the +x face (in the rounding's reach): still through that face
  expect_distance(w, Vec3(front - 10e-6, 0.5e-3, 1e-3), 0.0, -10e-6, Vec3::UnitX());
  // deep inside: through the nearest face, the thickness' half
  expect_distance(w, Vec3(1e-3, 0.5e-3, 2e-3), 0.0, -50e-6, Vec3::UnitX());
}

TEST(Walls, RotatedBoxUsesItsAxes) {
  Wall w = blade();
  const double a = 0.3;
  w.axes << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  const Vec3 face_normal = w.axes.col(0);
  const Vec3 p = w.center + (50e-6 + 7e-6) * face_normal;
  expect_distance(w, p, 0.0, 7e-6, face_normal);
}

TEST(Walls, OpenCylinderFromInsideOnlyWithinItsHeight) {
  Wall w;
  w.type = WallType::Cylinder;
  w.center = Vec3(1e-3, 1e-3, 0.0);
  w.radius = 800e-6;
  w.height = 2e-3;
  const Vec3 p = w.center + Vec3(0.6 * 700e-6, 0.8 * 700e-6, 1e-3);
  expect_distance(w, p, 0.0, 100e-6, -Vec3(0.6, 0.8, 0.0));
  Vec3 n;
  double d = 0.0;
  EXPECT_FALSE(w.surface_distance(p + Vec3(0, 0, 1.5e-3), 0.0, n, d));  // above the open top
  // the list's reach distance is defined above the rim too: hypot(radial, axial)
  EXPECT_NEAR(w.reach_distance(p + Vec3(0, 0, 1.5e-3), 0.0), std::hypot(100e-6, 0.5e-3), kTol);
  EXPECT_NEAR(w.reach_distance(p, 0.0), 100e-6, kTol);
}

TEST(Walls, PrescribedMotionMovesThePoseWithItsAnalyticVelocity) {
  Wall w = blade();
  w.motion.velocity = Vec3(25e-3, 0, 0);
  w.motion.start = 1e-3;
  w.motion.end = 3e-3;
  EXPECT_EQ(w.velocity_at(0.5e-3), Vec3::Zero());
  EXPECT_EQ(w.velocity_at(2e-3), Vec3(25e-3, 0, 0));
  EXPECT_EQ(w.velocity_at(3.5e-3), Vec3::Zero());
  EXPECT_NEAR(w.motion.displacement(0.5e-3).x(), 0.0, kTol);
  EXPECT_NEAR(w.motion.displacement(2e-3).x(), 25e-6, 1e-18);
  EXPECT_NEAR(w.motion.displacement(9e-3).x(), 50e-6, 1e-18);  // stopped at `end`
  // the face has moved with the pose
  expect_distance(w, Vec3(1e-3 + 50e-6 + 25e-6 + 5e-6, 0.5e-3, 1e-3), 2e-3, 5e-6, Vec3::UnitX());
  // the pose's derivative is the velocity: central difference inside the motion window
  const double h = 1e-7;
  const Vec3 rate = (w.motion.displacement(2e-3 + h) - w.motion.displacement(2e-3 - h)) / (2 * h);
  EXPECT_NEAR((rate - w.velocity_at(2e-3)).norm(), 0.0, 1e-9);
}

}  // namespace
}  // namespace ff
