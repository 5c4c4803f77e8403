#include "core/world/walls.hpp"

#include <algorithm>
#include <cmath>

namespace ff {

const char* wall_type_name(WallType type) {
  switch (type) {
    case WallType::Plane: return "plane";
    case WallType::Box: return "box";
    case WallType::Cylinder: return "cylinder";
  }
  return "?";
}

bool Wall::surface_distance(const Vec3& p, double t, Vec3& normal_out, double& distance) const {
  const Vec3 shift = motion.displacement(t);
  switch (type) {
    case WallType::Plane: {
      distance = (p - point - shift).dot(normal);
      normal_out = normal;
      return true;
    }
    case WallType::Box: {
      // a rounded box is its core box (smaller by edge_radius) grown by edge_radius: the distance
      // to the core less the radius, along the same normal
      const Vec3 core = half_extents - Vec3::Constant(edge_radius);
      const Vec3 local = axes.transpose() * (p - center - shift);
      const Vec3 clamped = local.cwiseMax(-core).cwiseMin(core);
      const Vec3 outside = local - clamped;
      const double d = outside.norm();
      if (d > 0.0) {
        distance = d - edge_radius;
        normal_out = axes * (outside / d);
        return true;
      }
      // inside the core: leave through its nearest face
      const Vec3 depth = core - local.cwiseAbs();
      int k = 0;
      depth.minCoeff(&k);
      Vec3 face = Vec3::Zero();
      face[k] = local[k] >= 0.0 ? 1.0 : -1.0;
      distance = -depth[k] - edge_radius;
      normal_out = axes * face;
      return true;
    }
    case WallType::Cylinder: {
      const Vec3 rel = p - center - shift;
      if (rel.z() < 0.0 || rel.z() > height) return false;
      const double r = std::hypot(rel.x(), rel.y());
      distance = radius - r;
      normal_out = r > 0.0 ? Vec3(-rel.x() / r, -rel.y() / r, 0.0) : Vec3::UnitX();
      return true;
    }
  }
  return false;
}

double Wall::reach_distance(const Vec3& p, double t) const {
  if (type == WallType::Cylinder) {
    const Vec3 rel = p - center - motion.displacement(t);
    const double radial = radius - std::hypot(rel.x(), rel.y());
    const double axial = std::max({0.0, -rel.z(), rel.z() - height});
    return axial > 0.0 ? std::hypot(radial, axial) : radial;
  }
  Vec3 normal;
  double distance = 0.0;
  surface_distance(p, t, normal, distance);
  return distance;
}

}  // namespace ff
