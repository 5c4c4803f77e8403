#include "core/io/snapshot.hpp"

#include <algorithm>
#include <numbers>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>
#include "core/model/sphere.hpp"

namespace ff::io {

namespace {
json vec(const Vec3& v) { return {v[0], v[1], v[2]}; }
const char* kColumns = "id,species,radius,mass,x,y,z,vx,vy,vz,wx,wy,wz";
}  // namespace

json snapshot_header(const World& world, const std::string& stage, std::int64_t step,
                     const std::string& solver) {
  json h;
  h["format"] = "fineflow-snapshot";
  h["version"] = kSnapshotVersion;
  h["solver"] = solver;
  h["stage"] = stage;
  h["time"] = world.time;
  h["step"] = step;
  h["box"] = {{"lo", vec(world.box.lo)},
              {"hi", vec(world.box.hi)},
              {"periodic", {world.box.periodic[0], world.box.periodic[1], world.box.periodic[2]}}};
  h["walls"] = json::array();
  for (const Wall& w : world.walls) {
    json j;
    j["name"] = w.name;
    j["type"] = wall_type_name(w.type);
    const Vec3 shift = w.motion.displacement(world.time);
    switch (w.type) {
      case WallType::Plane:
        j["point"] = vec(w.point + shift);
        j["normal"] = vec(w.normal);
        break;
      case WallType::Box:
        j["center"] = vec(w.center + shift);
        j["half_extents"] = vec(w.half_extents);
        break;
      case WallType::Cylinder:
        j["center"] = vec(w.center + shift);
        j["radius"] = w.radius;
        j["height"] = w.height;
        break;
    }
    j["velocity"] = vec(w.velocity_at(world.time));
    j["active"] = w.active;
    h["walls"].push_back(j);
  }
  h["species"] = json::array();
  for (const auto& s : world.species) h["species"].push_back(s.name);
  return h;
}

std::vector<SnapshotParticle> snapshot_rows(const World& world) {
  const Particles& p = world.particles;
  std::vector<int> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return p.id[a] < p.id[b]; });
  std::vector<SnapshotParticle> rows;
  rows.reserve(p.size());
  for (int i : order)
    rows.push_back({p.id[i], p.species[i], p.radius[i], p.mass[i], world.box.wrap(p.x[i]), p.v[i], p.w[i]});
  return rows;
}

void write_snapshot(const std::string& file, const Snapshot& s) {
  const std::string partial = file + ".partial";
  {
    std::FILE* out = std::fopen(partial.c_str(), "w");
    if (!out) throw std::runtime_error("cannot write " + partial);
    std::fprintf(out, "# fineflow-snapshot %s\n%s\n", s.header.dump().c_str(), kColumns);
    for (const auto& r : s.particles)
      std::fprintf(out,
                   "%lld,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                   static_cast<long long>(r.id), r.species, r.radius, r.mass, r.x[0], r.x[1], r.x[2],
                   r.v[0], r.v[1], r.v[2], r.w[0], r.w[1], r.w[2]);
    if (std::fclose(out) != 0) throw std::runtime_error("cannot write " + partial);
  }
  // a reader never sees a half-written snapshot
  if (std::rename(partial.c_str(), file.c_str()) != 0) throw std::runtime_error("cannot rename " + partial);
}

Snapshot read_snapshot(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot open the snapshot");
  Snapshot s;
  std::string line;
  const std::string magic = "# fineflow-snapshot ";
  if (!std::getline(in, line) || line.rfind(magic, 0) != 0)
    throw InputError(file, "not a fineflow snapshot (line 1 must start with '" + magic + "')");
  try {
    s.header = json::parse(line.substr(magic.size()));
  } catch (const json::parse_error& e) {
    throw InputError(file, std::string("corrupt snapshot header: ") + e.what());
  }
  if (!s.header.contains("version") || !s.header["version"].is_number_integer() ||
      s.header["version"].get<int>() != kSnapshotVersion)
    throw InputError(file, "snapshot version " + (s.header.contains("version") ? s.header["version"].dump() : "missing") +
                              " is not supported (this build reads version " + std::to_string(kSnapshotVersion) + ")");
  if (!std::getline(in, line) || line != kColumns)
    throw InputError(file, std::string("line 2 must be the column names ") + kColumns);
  int row = 2;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    SnapshotParticle p{};
    long long id = 0;
    const int n = std::sscanf(line.c_str(), "%lld,%d,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &id,
                              &p.species, &p.radius, &p.mass, &p.x[0], &p.x[1], &p.x[2], &p.v[0],
                              &p.v[1], &p.v[2], &p.w[0], &p.w[1], &p.w[2]);
    if (n != 13) throw InputError(file + ":" + std::to_string(row), "expected 13 comma-separated values");
    p.id = id;
    s.particles.push_back(p);
  }
  return s;
}

World snapshot_world(const Snapshot& snapshot, const std::string& file) {
  const json& h = snapshot.header;
  auto vec3 = [&](const json& j, const std::string& what) {
    if (!j.is_array() || j.size() != 3) throw InputError(file, what + " must be an array of 3 numbers");
    return Vec3(j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>());
  };
  World w;
  try {
    w.time = h.at("time").get<double>();
    w.box.lo = vec3(h.at("box").at("lo"), "box.lo");
    w.box.hi = vec3(h.at("box").at("hi"), "box.hi");
    for (int k = 0; k < 3; ++k) w.box.periodic[k] = h.at("box").at("periodic").at(k).get<bool>();
    for (const auto& name : h.at("species")) {
      model::Material m;
      m.name = name.get<std::string>();
      w.species.push_back(m);
    }
    w.wall_materials = {model::Material{}};
    for (const auto& j : h.at("walls")) {
      Wall wall;
      wall.name = j.at("name").get<std::string>();
      wall.active = j.at("active").get<bool>();
      const std::string type = j.at("type").get<std::string>();
      if (type == wall_type_name(WallType::Plane)) {
        wall.type = WallType::Plane;
        wall.point = vec3(j.at("point"), "walls[].point");
        wall.normal = vec3(j.at("normal"), "walls[].normal");
      } else if (type == wall_type_name(WallType::Box)) {
        wall.type = WallType::Box;
        wall.center = vec3(j.at("center"), "walls[].center");
        wall.half_extents = vec3(j.at("half_extents"), "walls[].half_extents");
      } else if (type == wall_type_name(WallType::Cylinder)) {
        wall.type = WallType::Cylinder;
        wall.center = vec3(j.at("center"), "walls[].center");
        wall.radius = j.at("radius").get<double>();
        wall.height = j.at("height").get<double>();
      } else {
        throw InputError(file, "wall '" + wall.name + "': unknown type '" + type + "'");
      }
      w.walls.push_back(wall);
    }
  } catch (const json::exception& e) {
    throw InputError(file, std::string("snapshot header: ") + e.what());
  }
  for (const SnapshotParticle& p : snapshot.particles) {
    const double volume = model::sphere_volume(p.radius);
    w.particles.add(p.id, p.species, p.radius, p.mass / volume, p.x, p.v, p.w);
  }
  return w;
}

}  // namespace ff::io
