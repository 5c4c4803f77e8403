#include "core/io/snapshot.hpp"

#include <algorithm>
#include <numbers>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>
#include "core/io/file_write.hpp"
#include "core/io/json_shapes.hpp"
#include "core/model/sphere.hpp"

namespace ff::io {

namespace {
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
  h["box"] = {{"lo", vec3_json(world.box.lo)},
              {"hi", vec3_json(world.box.hi)},
              {"periodic", {world.box.periodic[0], world.box.periodic[1], world.box.periodic[2]}}};
  h["walls"] = json::array();
  for (const Wall& w : world.walls) h["walls"].push_back(wall_json(w, WallForm::Snapshot, world.time));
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
  write_fault("snapshot", file);
  {
    std::FILE* out = std::fopen(partial.c_str(), "w");
    if (!out) throw std::runtime_error("cannot write " + partial);
    std::fprintf(out, "# fineflow-snapshot %s\n%s\n", s.header.dump().c_str(), kColumns);
    for (const auto& r : s.particles)
      std::fprintf(out,
                   "%lld,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                   static_cast<long long>(r.id), r.species, r.radius, r.mass, r.x[0], r.x[1], r.x[2],
                   r.v[0], r.v[1], r.v[2], r.w[0], r.w[1], r.w[2]);
    const bool failed = std::ferror(out);
    if (std::fclose(out) != 0 || failed) throw std::runtime_error("cannot write " + partial);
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

PeriodicBox snapshot_box(const json& header, const std::string& file) {
  json scratch;
  ObjectReader h(header, file + " header", scratch, Units::si_only);
  const json* object = h.object("box", true);
  ObjectReader r(*object, h.path_of("box"), scratch["box"], Units::si_only);
  PeriodicBox box;
  box.lo = r.vector("lo", Dimension::Length);
  box.hi = r.vector("hi", Dimension::Length);
  const json* flags = r.array("periodic", true);
  if (flags->size() != 3) throw InputError(r.path_of("periodic"), "must be an array of 3 booleans");
  for (int k = 0; k < 3; ++k) {
    if (!(*flags)[k].is_boolean()) throw InputError(r.path_of("periodic"), "must be an array of 3 booleans");
    box.periodic[k] = (*flags)[k].get<bool>();
    if (box.periodic[k] && !(box.hi[k] > box.lo[k])) throw InputError(r.path(), "a periodic axis needs hi > lo");
  }
  return box;
}

std::vector<Wall> snapshot_walls(const json& header, const std::string& file) {
  json scratch;
  ObjectReader h(header, file + " header", scratch, Units::si_only);
  const json* list = h.array("walls", true);
  std::vector<Wall> walls;
  for (std::size_t i = 0; i < list->size(); ++i) {
    json entry;
    ObjectReader r((*list)[i], h.path_of("walls[" + std::to_string(i) + "]"), entry, Units::si_only);
    Wall w;
    read_wall(r, WallForm::Snapshot, w);
    walls.push_back(w);
  }
  return walls;
}

World snapshot_world(const Snapshot& snapshot, const std::string& file) {
  const json& h = snapshot.header;
  World w;
  w.box = snapshot_box(h, file);
  w.walls = snapshot_walls(h, file);
  w.wall_materials = {model::Material{}};
  try {
    w.time = h.at("time").get<double>();
    for (const auto& name : h.at("species")) {
      model::Material m;
      m.name = name.get<std::string>();
      w.species.push_back(m);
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
