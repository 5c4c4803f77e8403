#include "core/metrics/particle_set.hpp"

#include <cmath>
#include <numbers>

#include "core/search/neighbour_list.hpp"
#include "core/model/sphere.hpp"

namespace ff::metrics {

namespace {
Vec3 vec3(const io::json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw io::InputError(path, "must be an array of 3 numbers");
  return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}
double number(const io::json& j, const std::string& key, const std::string& path) {
  if (!j.contains(key) || !j[key].is_number()) throw io::InputError(path + "." + key, "must be a number");
  return j[key].get<double>();
}
const io::json& member(const io::json& j, const std::string& key, const std::string& path) {
  if (!j.is_object() || !j.contains(key)) throw io::InputError(path + "." + key, "is missing");
  return j[key];
}
}  // namespace

Particles particles_from_snapshot(const io::Snapshot& s) {
  Particles p;
  for (const io::SnapshotParticle& r : s.particles) {
    const double volume = model::sphere_volume(r.radius);
    p.add(r.id, r.species, r.radius, r.mass / volume, r.x, r.v, r.w);
    p.mass.back() = r.mass;  // exact, not recomputed from the density
  }
  return p;
}

PeriodicBox box_from_header(const io::json& header, const std::string& where) {
  const io::json& b = member(header, "box", where + " header");
  PeriodicBox box;
  box.lo = vec3(member(b, "lo", where + " header.box"), where + " header.box.lo");
  box.hi = vec3(member(b, "hi", where + " header.box"), where + " header.box.hi");
  const io::json& flags = member(b, "periodic", where + " header.box");
  if (!flags.is_array() || flags.size() != 3)
    throw io::InputError(where + " header.box.periodic", "must be an array of 3 booleans");
  for (int k = 0; k < 3; ++k) {
    if (!flags[k].is_boolean()) throw io::InputError(where + " header.box.periodic", "must be an array of 3 booleans");
    box.periodic[k] = flags[k].get<bool>();
    if (box.periodic[k] && !(box.hi[k] > box.lo[k]))
      throw io::InputError(where + " header.box", "a periodic axis needs hi > lo");
  }
  return box;
}

std::vector<Wall> walls_from_header(const io::json& header, const std::string& where) {
  std::vector<Wall> walls;
  const io::json& list = member(header, "walls", where + " header");
  if (!list.is_array()) throw io::InputError(where + " header.walls", "must be an array");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const io::json& j = list[i];
    const std::string path = where + " header.walls[" + std::to_string(i) + "]";
    Wall w;
    const io::json& name = member(j, "name", path);
    const io::json& type = member(j, "type", path);
    if (!name.is_string() || !type.is_string()) throw io::InputError(path, "name and type must be strings");
    w.name = name.get<std::string>();
    const std::string t = type.get<std::string>();
    if (t == "plane") {
      w.type = WallType::Plane;
      w.point = vec3(member(j, "point", path), path + ".point");
      w.normal = vec3(member(j, "normal", path), path + ".normal");
      if (!(w.normal.norm() > 0.0)) throw io::InputError(path + ".normal", "must be non-zero");
      w.normal.normalize();
    } else if (t == "box") {
      w.type = WallType::Box;
      w.center = vec3(member(j, "center", path), path + ".center");
      w.half_extents = vec3(member(j, "half_extents", path), path + ".half_extents");
    } else if (t == "cylinder") {
      w.type = WallType::Cylinder;
      w.center = vec3(member(j, "center", path), path + ".center");
      w.radius = number(j, "radius", path);
      w.height = number(j, "height", path);
    } else {
      throw io::InputError(path + ".type", "is \"" + t + "\", allowed plane, box, cylinder");
    }
    if (j.contains("active") && !j["active"].is_boolean()) throw io::InputError(path + ".active", "must be true or false");
    w.active = !j.contains("active") || j["active"].get<bool>();
    walls.push_back(w);
  }
  return walls;
}

const Wall* find_wall(const std::vector<Wall>& walls, const std::string& name) {
  for (const Wall& w : walls)
    if (w.name == name) return &w;
  return nullptr;
}

std::vector<ClosePair> close_pairs(const Particles& p, const PeriodicBox& box) {
  // The engine's list with the vdW slot on and no skin holds every pair with d < Ra + Rb +
  // Req/4; a skin of a part in 1e9 of the smallest radius keeps pairs exactly at zmax.
  double r_min = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) r_min = i ? std::min(r_min, p.radius[i]) : p.radius[i];
  model::Laws laws;
  laws.adhesion = true;
  NeighbourList list;
  list.build(p, box, {}, 0.0, laws, 1e-9 * r_min);
  std::vector<ClosePair> out;
  for (int a = 0; a < int(p.size()); ++a)
    for (int q = list.row_begin[a]; q < list.row_begin[a + 1]; ++q) {
      const int b = list.partner[q];
      const double d = (p.x[b] + list.shift(q) - p.x[a]).norm();
      const double ra = p.radius[a], rb = p.radius[b];
      const double req = ra * rb / (ra + rb);
      const double gap = d - ra - rb;
      if (gap <= model::vdw_range(req)) out.push_back({a, b, gap, req, d});
    }
  return out;
}

bool wall_gap(const Wall& wall, const Vec3& x, double radius, double& gap) {
  if (!wall.active) return false;
  Vec3 normal;
  double distance = 0.0;
  if (!wall.surface_distance(x, 0.0, normal, distance)) return false;
  gap = distance - radius;
  return true;
}

namespace {
// Per particle, the pairs and active walls whose surface gap passes `counts(gap, req)`.
template <class Counts>
std::vector<int> neighbour_counts(const Particles& p, const std::vector<ClosePair>& pairs,
                                  const std::vector<Wall>& walls, Counts counts) {
  std::vector<int> count(p.size(), 0);
  for (const ClosePair& c : pairs)
    if (counts(c.gap, c.req)) {
      ++count[c.a];
      ++count[c.b];
    }
  for (std::size_t i = 0; i < p.size(); ++i)
    for (const Wall& w : walls) {
      double gap = 0.0;
      if (wall_gap(w, p.x[i], p.radius[i], gap) && counts(gap, p.radius[i])) ++count[i];
    }
  return count;
}
}  // namespace

std::vector<int> contact_counts(const Particles& p, const std::vector<ClosePair>& pairs,
                                const std::vector<Wall>& walls) {
  return neighbour_counts(p, pairs, walls, [](double gap, double) { return gap < 0.0; });
}

std::vector<int> interaction_counts(const Particles& p, const std::vector<ClosePair>& pairs,
                                    const std::vector<Wall>& walls) {
  return neighbour_counts(p, pairs, walls, [](double gap, double req) { return gap <= model::vdw_range(req); });
}

}  // namespace ff::metrics
