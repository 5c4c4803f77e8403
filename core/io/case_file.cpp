#include "core/io/case_file.hpp"

#include <cstdio>
#include <cstdlib>
#include <map>

namespace ff::io {

namespace {

model::Slots read_model(ObjectReader& root) {
  model::Slots slots;
  json& canon = root.canonical_slot("model");
  const json* object = root.object("model", false);
  const json empty = json::object();
  ObjectReader r(object ? *object : empty, root.path_of("model"), canon);
  const bool viscel = r.text("profile", "paper", {"paper", "yade_viscel"}) == "yade_viscel";
  slots.profile = viscel ? model::Profile::yade_viscel : model::Profile::paper;
  slots.normal = r.text("normal", "linear_spring_dashpot", {"linear_spring_dashpot", "none"}) != "none";
  slots.tangential = r.text("tangential", "incremental_coulomb", {"incremental_coulomb", "none"}) != "none";
  // YADE's ViscEl law has neither rolling resistance nor vdW: the profile turns them off
  slots.rolling = r.text("rolling", viscel ? "none" : "spring_slider", {"spring_slider", "none"}) != "none";
  slots.adhesion = r.text("adhesion", viscel ? "none" : "vdw_ramp", {"vdw_ramp", "none"}) != "none";
  if (viscel && slots.rolling)
    throw CaseError(r.path_of("rolling"), "must be \"none\" with profile yade_viscel (YADE's ViscEl law has no rolling resistance)");
  if (viscel && slots.adhesion)
    throw CaseError(r.path_of("adhesion"), "must be \"none\" with profile yade_viscel (YADE's ViscEl law has no vdW)");
  r.finish();
  return slots;
}

model::Material read_material(const json& object, const std::string& name, const std::string& path,
                              json& canon) {
  ObjectReader r(object, path, canon);
  model::Material m;
  m.name = name;
  m.density = r.number("density", Dimension::Density, 5500.0, positive());
  m.modulus = r.number("modulus", Dimension::Pressure, 10e6, positive());
  m.restitution = r.number("restitution", Dimension::Dimensionless, 0.6, {0.0, 1.0, true, false});
  m.stiffness_ratio = r.number("stiffness_ratio", Dimension::Dimensionless, 2.0, positive());
  m.friction = r.number("friction", Dimension::Dimensionless, 0.35, non_negative());
  m.rolling_friction = r.number("rolling_friction", Dimension::Dimensionless, 0.2, non_negative());
  m.hamaker = r.number("hamaker", Dimension::Energy, 1.6e-19, non_negative());
  m.z0 = r.number("z0", Dimension::Length, 0.7e-9, positive());
  r.finish();
  return m;
}

std::map<std::string, model::Material> read_materials(ObjectReader& root) {
  std::map<std::string, model::Material> out;
  json& canon = root.canonical_slot("materials");
  canon = json::object();
  const json* object = root.object("materials", false);
  if (!object) {
    out["steel"] = read_material(json::object(), "steel", root.path_of("materials.steel"), canon["steel"]);
    return out;
  }
  if (object->empty()) throw CaseError(root.path_of("materials"), "must define at least one material");
  for (auto it = object->begin(); it != object->end(); ++it)
    out[it.key()] = read_material(it.value(), it.key(), root.path_of("materials." + it.key()), canon[it.key()]);
  return out;
}

const model::Material& find_material(const std::map<std::string, model::Material>& materials,
                                     const std::string& name, const std::string& path) {
  const auto it = materials.find(name);
  if (it == materials.end()) {
    std::string known;
    for (const auto& [k, v] : materials) known += (known.empty() ? "" : ", ") + k;
    throw CaseError(path, "unknown material \"" + name + "\" (defined: " + known + ")");
  }
  return it->second;
}

CommonSpec read_common(ObjectReader& root, const std::string& case_type) {
  CommonSpec c;
  c.case_type = case_type;
  c.name = root.text("name", case_type);
  c.seed = root.integer("seed", 1, non_negative());
  c.slots = read_model(root);
  {
    const json* object = root.object("timestep", false);
    const json empty = json::object();
    ObjectReader r(object ? *object : empty, root.path_of("timestep"), root.canonical_slot("timestep"));
    if (r.has("dt") && r.has("safety"))
      throw CaseError(r.path(), "give either dt or safety, not both");
    if (r.has("dt")) c.timestep.dt = r.number("dt", Dimension::Time, {}, positive());
    else c.timestep.safety = r.number("safety", Dimension::Dimensionless, 0.2, {0.0, 1.0, true, false});
    c.timestep.force = r.boolean("force", false);
    r.finish();
  }
  {
    const json* object = root.object("output", false);
    const json empty = json::object();
    ObjectReader r(object ? *object : empty, root.path_of("output"), root.canonical_slot("output"));
    c.output.interval = r.number("interval", Dimension::Time, 0.0, non_negative());
    c.output.vtk = r.boolean("vtk", true);
    c.output.progress_seconds = r.number("progress_seconds", Dimension::Time, 2.0, positive());
    r.finish();
  }
  {
    const json* object = root.object("engine", false);
    const json empty = json::object();
    ObjectReader r(object ? *object : empty, root.path_of("engine"), root.canonical_slot("engine"));
    c.skin = r.number("skin", Dimension::Length, 0.0, non_negative());
    c.energy_ledger = r.boolean("energy_ledger", true);
    c.overlap_tolerance = r.number("overlap_tolerance", Dimension::Dimensionless, 0.01, {0.0, 1.0});
    r.finish();
  }
  return c;
}

WallMotion read_motion(ObjectReader& parent) {
  WallMotion m;
  const json* object = parent.object("motion", false);
  const json empty = json::object();
  ObjectReader r(object ? *object : empty, parent.path_of("motion"), parent.canonical_slot("motion"));
  m.velocity = r.vector("velocity", Dimension::Velocity, Vec3::Zero());
  m.start = r.number("start", Dimension::Time, 0.0, non_negative());
  const double end = r.number("end", Dimension::Time, -1.0);  // -1: never stops
  if (end >= 0.0) {
    if (end < m.start) throw CaseError(r.path_of("end"), "must be >= start");
    m.end = end;
  } else if (end != -1.0) {
    throw CaseError(r.path_of("end"), "must be >= 0, or -1 for a motion that never stops");
  }
  r.finish();
  return m;
}

Wall read_wall(const json& object, const std::string& path, json& canon, int index,
               const std::map<std::string, int>& wall_material_index) {
  ObjectReader r(object, path, canon);
  Wall w;
  w.name = r.text("name", "wall" + std::to_string(index));
  const std::string type = r.text("type", {}, {"plane", "box", "cylinder"});
  if (type == "plane") {
    w.type = WallType::Plane;
    w.point = r.vector("point", Dimension::Length);
    const Vec3 n = r.vector("normal", Dimension::Dimensionless);
    if (!(n.norm() > 0.0)) throw CaseError(r.path_of("normal"), "must be a non-zero vector");
    w.normal = n.normalized();
  } else if (type == "box") {
    w.type = WallType::Box;
    w.center = r.vector("center", Dimension::Length);
    w.half_extents = r.vector("half_extents", Dimension::Length);
    if (!(w.half_extents.minCoeff() > 0.0))
      throw CaseError(r.path_of("half_extents"), "every half extent must be > 0");
  } else {
    w.type = WallType::Cylinder;
    w.center = r.vector("center", Dimension::Length);
    w.radius = r.number("radius", Dimension::Length, {}, positive());
    w.height = r.number("height", Dimension::Length, {}, positive());
  }
  // particle-blade and particle-cylinder vdW off by default, the bed's on (MODEL.md [choice])
  w.adhesion = r.boolean("adhesion", w.type == WallType::Plane);
  w.active = r.boolean("active", true);
  const std::string material = r.text("material", wall_material_index.begin()->first);
  const auto it = wall_material_index.find(material);
  if (it == wall_material_index.end()) throw CaseError(r.path_of("material"), "unknown material \"" + material + "\"");
  w.material = it->second;
  w.motion = read_motion(r);
  r.finish();
  return w;
}

SceneCase read_scene(ObjectReader& root) {
  SceneCase s;
  s.common = read_common(root, "scene");
  const auto materials = read_materials(root);
  World& world = s.world;

  // species: a list of {name, material}; default one species per material
  std::map<std::string, int> species_index;
  {
    json& canon = root.canonical_slot("species");
    canon = json::array();
    const json* list = root.array("species", false);
    std::vector<std::pair<std::string, std::string>> entries;
    if (!list) {
      for (const auto& [name, m] : materials) entries.emplace_back(name, name);
      for (const auto& [name, m] : entries) canon.push_back({{"name", name}, {"material", m}});
    } else {
      if (list->empty()) throw CaseError(root.path_of("species"), "must list at least one species");
      for (std::size_t i = 0; i < list->size(); ++i) {
        json entry;
        ObjectReader r((*list)[i], root.path_of("species[" + std::to_string(i) + "]"), entry);
        const std::string name = r.text("name");
        const std::string material = r.text("material", materials.begin()->first);
        find_material(materials, material, r.path_of("material"));
        if (species_index.count(name) || std::any_of(entries.begin(), entries.end(), [&](auto& e) { return e.first == name; }))
          throw CaseError(r.path_of("name"), "species \"" + name + "\" is defined twice");
        r.finish();
        entries.emplace_back(name, material);
        canon.push_back(entry);
      }
    }
    for (const auto& [name, material] : entries) {
      model::Material m = find_material(materials, material, root.path_of("species"));
      m.name = name;
      species_index[name] = int(world.species.size());
      world.species.push_back(m);
    }
  }
  std::map<std::string, int> wall_material_index;
  for (const auto& [name, m] : materials) {
    wall_material_index[name] = int(world.wall_materials.size());
    world.wall_materials.push_back(m);
  }

  world.gravity = root.vector("gravity", Dimension::Acceleration, Vec3(0.0, 0.0, -9.81));
  {
    const json* object = root.object("domain", true);
    ObjectReader r(*object, root.path_of("domain"), root.canonical_slot("domain"));
    world.box.lo = r.vector("lo", Dimension::Length);
    world.box.hi = r.vector("hi", Dimension::Length);
    world.box.periodic = r.flags3("periodic", {false, false, false});
    for (int k = 0; k < 3; ++k)
      if (!(world.box.hi[k] > world.box.lo[k]))
        throw CaseError(r.path_of("hi"), "must exceed domain.lo on every axis");
    r.finish();
  }
  s.duration = root.number("duration", Dimension::Time, {}, positive());

  {
    json& canon = root.canonical_slot("particles");
    canon = json::array();
    const json* list = root.array("particles", true);
    for (std::size_t i = 0; i < list->size(); ++i) {
      json entry;
      const std::string path = root.path_of("particles[" + std::to_string(i) + "]");
      ObjectReader r((*list)[i], path, entry);
      const double radius = r.number("radius", Dimension::Length, {}, positive());
      const std::string sp = r.text("species", world.species.front().name);
      const auto it = species_index.find(sp);
      if (it == species_index.end()) throw CaseError(r.path_of("species"), "unknown species \"" + sp + "\"");
      const double density = r.number("density", Dimension::Density, world.species[it->second].density, positive());
      Vec3 x = r.vector("position", Dimension::Length);
      const Vec3 v = r.vector("velocity", Dimension::Velocity, Vec3::Zero());
      const Vec3 w = r.vector("angular_velocity", Dimension::AngularVelocity, Vec3::Zero());
      for (int k = 0; k < 3; ++k)
        if (world.box.periodic[k] && (x[k] < world.box.lo[k] || x[k] >= world.box.hi[k]))
          throw CaseError(r.path_of("position"), "lies outside the periodic domain along axis " + std::to_string(k));
      r.finish();
      world.particles.add(std::int64_t(i), it->second, radius, density, x, v, w);
      canon.push_back(entry);
    }
  }
  {
    json& canon = root.canonical_slot("walls");
    canon = json::array();
    const json* list = root.array("walls", false);
    if (list)
      for (std::size_t i = 0; i < list->size(); ++i) {
        json entry;
        world.walls.push_back(read_wall((*list)[i], root.path_of("walls[" + std::to_string(i) + "]"),
                                        entry, int(i), wall_material_index));
        canon.push_back(entry);
      }
  }
  return s;
}

}  // namespace

namespace {
// Numbers at 15 significant digits: "400 um", "0.4 mm" and 4e-4 differ in the last bit after
// unit conversion but are one case.
json rounded(const json& j) {
  if (j.is_number_float()) {
    char b[32];
    std::snprintf(b, sizeof b, "%.15g", j.get<double>());
    return std::strtod(b, nullptr);
  }
  if (j.is_array() || j.is_object()) {
    json out = j;
    for (auto it = out.begin(); it != out.end(); ++it) *it = rounded(*it);
    return out;
  }
  return j;
}
}  // namespace

std::string hash_canonical(const json& canonical) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char ch : rounded(canonical).dump()) {
    h ^= ch;
    h *= 1099511628211ULL;
  }
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

CaseFile parse_case(const json& document) {
  CaseFile out;
  out.canonical = json::object();
  ObjectReader root(document, "$", out.canonical);
  out.case_type = root.text("case_type", {}, {"scene"});
  if (out.case_type == "scene") out.scene = read_scene(root);
  root.finish();
  out.case_id = hash_canonical(out.canonical);
  return out;
}

CaseFile load_case(const std::string& file) { return parse_case(load_json_file(file)); }

EngineOptions engine_options(const CommonSpec& common, const model::TimestepBound& bound) {
  EngineOptions o;
  o.dt = common.timestep.dt ? *common.timestep.dt : common.timestep.safety * bound.dt_critical;
  o.force_timestep = common.timestep.force;
  o.skin = common.skin;
  o.track_energy = common.energy_ledger;
  o.overlap_tolerance = common.overlap_tolerance;
  return o;
}

}  // namespace ff::io
