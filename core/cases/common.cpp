#include "core/cases/common.hpp"

#include <sstream>

namespace ff::cases {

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

}  // namespace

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

namespace {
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
}  // namespace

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

EngineOptions engine_options(const CommonSpec& common, const model::TimestepBound& bound) {
  EngineOptions o;
  o.dt = common.timestep.dt ? *common.timestep.dt : common.timestep.safety * bound.dt_critical;
  o.force_timestep = common.timestep.force;
  o.skin = common.skin;
  o.track_energy = common.energy_ledger;
  o.overlap_tolerance = common.overlap_tolerance;
  return o;
}

Engine make_engine(World world, const CommonSpec& common) {
  const model::TimestepBound bound = ff::timestep_bound(world, common.slots);
  const EngineOptions options = engine_options(common, bound);
  if (options.dt > bound.dt_critical && !common.timestep.force) {
    std::ostringstream s;
    s << "dt = " << options.dt << " s is above the stability bound " << bound.dt_critical << " s ("
      << bound.controlling << ", " << (bound.modes.empty() ? "" : "see `fineflow timestep`")
      << "); lower it or set timestep.force = true";
    throw io::CaseError("$.timestep.dt", s.str());
  }
  return Engine(std::move(world), common.slots, options);
}

}  // namespace ff::cases
