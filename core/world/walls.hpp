#pragma once
#include <limits>
#include <string>
#include <vector>

#include "core/model/vec.hpp"

namespace ff {

enum class WallType { Plane, Box, Cylinder };

const char* wall_type_name(WallType type);

// Prescribed rigid translation: at rest until `start`, velocity `velocity` until `end`, at rest
// after. The velocity is the analytic derivative of the pose.
struct WallMotion {
  Vec3 velocity = Vec3::Zero();
  double start = 0.0;
  double end = std::numeric_limits<double>::infinity();

  Vec3 displacement(double t) const {
    const double moved = std::min(std::max(t, start), end) - start;
    return velocity * moved;
  }
  Vec3 velocity_at(double t) const { return (t >= start && t < end) ? velocity : Vec3::Zero(); }
};

// A wall is a particle of infinite radius and mass in the contact model; only its geometry
// differs. Geometry is given at t = 0 and moved by `motion`.
struct Wall {
  std::string name;
  WallType type = WallType::Plane;
  // plane: a point and the unit normal pointing into the particle side
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  // box: centre, half extents along its axes, axes as the columns of a rotation
  Vec3 center = Vec3::Zero();
  Vec3 half_extents = Vec3::Zero();
  Mat3 axes = Mat3::Identity();
  // box: edges and corners rounded with this radius (the box is the set of points within
  // edge_radius of a box smaller by edge_radius on every side); 0 = square edges
  double edge_radius = 0.0;
  // cylinder (open, axis along z, particles inside): bottom centre `center`, radius, height
  double radius = 0.0;
  double height = 0.0;

  WallMotion motion;
  int material = 0;       // index into the wall materials
  bool adhesion = true;   // vdW between particles and this wall
  bool active = true;     // an inactive wall (removed) exerts nothing

  Vec3 velocity_at(double t) const { return motion.velocity_at(t); }

  // Distance from the wall surface to the point p at time t and the unit normal from the wall
  // towards p. Returns false where the wall has no surface facing p (outside a cylinder's
  // height).
  bool surface_distance(const Vec3& p, double t, Vec3& normal_out, double& distance) const;

  // A lower bound of the distance from p to the wall's surface (the neighbour list's test);
  // unlike surface_distance it is defined everywhere (outside a cylinder's height too).
  double reach_distance(const Vec3& p, double t) const;
};

}  // namespace ff
