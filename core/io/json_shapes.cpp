#include "core/io/json_shapes.hpp"

#include <array>
#include <cmath>

namespace ff::io {

// ---- 3-vector


// ---- material

namespace {
struct MaterialField {
  const char* key;
  double model::Material::*member;
  Dimension dimension;
  Range range;
};
// The one list of a material's keys: the reader and the writer both walk it.
const std::array<MaterialField, 8>& material_fields() {
  static const std::array<MaterialField, 8> fields = {{
      {"density", &model::Material::density, Dimension::Density, positive()},
      {"modulus", &model::Material::modulus, Dimension::Pressure, positive()},
      {"restitution", &model::Material::restitution, Dimension::Dimensionless, {0.0, 1.0, true, false}},
      {"stiffness_ratio", &model::Material::stiffness_ratio, Dimension::Dimensionless, positive()},
      {"friction", &model::Material::friction, Dimension::Dimensionless, non_negative()},
      {"rolling_friction", &model::Material::rolling_friction, Dimension::Dimensionless, non_negative()},
      {"hamaker", &model::Material::hamaker, Dimension::Energy, non_negative()},
      {"z0", &model::Material::z0, Dimension::Length, positive()},
  }};
  return fields;
}
}  // namespace

json material_json(const model::Material& m) {
  json j = {{"name", m.name}};
  for (const MaterialField& f : material_fields()) j[f.key] = m.*f.member;
  return j;
}

model::Material read_material(ObjectReader& r, const std::string& name) {
  const model::Material defaults;
  model::Material m;
  m.name = name;
  for (const MaterialField& f : material_fields())
    m.*f.member = r.number(f.key, f.dimension, defaults.*f.member, f.range);
  r.finish();
  return m;
}

// ---- wall

namespace {

constexpr std::array<WallType, 3> kWallTypes = {WallType::Plane, WallType::Box, WallType::Cylinder};

// geometry at t = 0 shifted by `shift` (the Snapshot form's pose), or as it is (nullptr): adding a
// zero shift would turn a -0.0 into 0.0 in the other forms' output
void write_geometry(json& j, const Wall& w, const Vec3* shift) {
  auto at = [&](const Vec3& p) { return vec3_json(shift ? Vec3(p + *shift) : p); };
  j["type"] = wall_type_name(w.type);
  switch (w.type) {
    case WallType::Plane:
      j["point"] = at(w.point);
      j["normal"] = vec3_json(w.normal);
      break;
    case WallType::Box:
      j["center"] = at(w.center);
      j["half_extents"] = vec3_json(w.half_extents);
      if (w.edge_radius > 0.0) j["edge_radius"] = w.edge_radius;  // absent = square edges, as before the key existed
      break;
    case WallType::Cylinder:
      j["center"] = at(w.center);
      j["radius"] = w.radius;
      j["height"] = w.height;
      break;
  }
}

void read_geometry(ObjectReader& r, Wall& w) {
  const std::string type = r.text("type");
  bool known = false;
  for (WallType t : kWallTypes)
    if (type == wall_type_name(t)) w.type = t, known = true;
  if (!known)
    throw InputError(r.path_of("type"), "is \"" + type + "\" (wall \"" + w.name +
                                            "\"), allowed: \"plane\", \"box\", \"cylinder\"");
  switch (w.type) {
    case WallType::Plane: {
      w.point = r.vector("point", Dimension::Length);
      const Vec3 n = r.vector("normal", Dimension::Dimensionless);
      if (!(n.norm() > 0.0)) throw InputError(r.path_of("normal"), "must be a non-zero vector");
      w.normal = n.normalized();
      break;
    }
    case WallType::Box:
      w.center = r.vector("center", Dimension::Length);
      w.half_extents = r.vector("half_extents", Dimension::Length);
      if (!(w.half_extents.minCoeff() > 0.0))
        throw InputError(r.path_of("half_extents"), "every half extent must be > 0");
      w.edge_radius = r.number("edge_radius", Dimension::Length, 0.0, {0.0, w.half_extents.minCoeff(), false, false});
      break;
    case WallType::Cylinder:
      w.center = r.vector("center", Dimension::Length);
      w.radius = r.number("radius", Dimension::Length, {}, positive());
      w.height = r.number("height", Dimension::Length, {}, positive());
      break;
  }
}

// Case files: every key optional, end -1 = never stops, checked against start. The stored forms
// (World, State): every key required, end null = never stops, taken as written (a restore is exact).
WallMotion read_motion(ObjectReader& r, bool case_file) {
  WallMotion m;
  if (case_file) {
    m.velocity = r.vector("velocity", Dimension::Velocity, Vec3::Zero());
    m.start = r.number("start", Dimension::Time, 0.0, non_negative());
    const double end = r.number("end", Dimension::Time, -1.0);  // -1: never stops
    if (end >= 0.0) {
      if (end < m.start) throw InputError(r.path_of("end"), "must be >= start");
      m.end = end;
    } else if (end != -1.0) {
      throw InputError(r.path_of("end"), "must be >= 0, or -1 for a motion that never stops");
    }
    return m;
  }
  m.velocity = r.vector("velocity", Dimension::Velocity);
  m.start = r.number("start", Dimension::Time);
  if (!r.has("end")) throw InputError(r.path_of("end"), "is required (a time in s, or null for a motion that never stops)");
  if (!r.null("end")) m.end = r.number("end", Dimension::Time);
  return m;
}

}  // namespace

json motion_json(const WallMotion& m) {
  return {{"velocity", vec3_json(m.velocity)},
          {"start", m.start},
          {"end", std::isfinite(m.end) ? json(m.end) : json(nullptr)}};
}

json wall_json(const Wall& w, WallForm form, double time) {
  json j;
  j["name"] = w.name;
  j["active"] = w.active;
  switch (form) {
    case WallForm::CaseFile:
      // a case file's canonical form is written by its reader (ObjectReader), units resolved
      throw std::logic_error("wall_json: the case-file form is written by read_wall");
    case WallForm::Snapshot: {
      const Vec3 shift = w.motion.displacement(time);
      write_geometry(j, w, &shift);
      j["velocity"] = vec3_json(w.velocity_at(time));
      break;
    }
    case WallForm::World:
      // the box's axes are not part of the format
      if (w.type == WallType::Box && !w.axes.isIdentity())
        throw std::invalid_argument("wall " + w.name + ": rotated boxes are not exported");
      write_geometry(j, w, nullptr);
      j["material"] = w.material;
      j["adhesion"] = w.adhesion;
      j["motion"] = motion_json(w.motion);
      break;
    case WallForm::State:
      j.update(motion_json(w.motion));
      break;
  }
  return j;
}

void read_wall(ObjectReader& r, WallForm form, Wall& w, const WallReadOptions& options) {
  if (form == WallForm::State) {
    const std::string name = r.text("name");
    if (name != w.name) throw InputError(r.path_of("name"), "is \"" + name + "\", the case's wall here is " + w.name);
    w.active = r.boolean("active");
    w.motion = read_motion(r, false);
    return;
  }
  const bool case_file = form == WallForm::CaseFile;
  w.name = case_file ? r.text("name", "wall" + std::to_string(options.index)) : r.text("name");
  read_geometry(r, w);
  if (case_file) {
    // particle-blade and particle-cylinder vdW off by default, the bed's on (docs/model.md [choice])
    w.adhesion = r.boolean("adhesion", w.type == WallType::Plane);
    w.active = r.boolean("active", true);
    const std::map<std::string, int>& index = *options.material_index;
    const std::string material = r.text("material", index.begin()->first);
    const auto it = index.find(material);
    if (it == index.end()) throw InputError(r.path_of("material"), "unknown material \"" + material + "\"");
    w.material = it->second;
    const json* object = r.object("motion", false);
    const json empty = json::object();
    ObjectReader m(object ? *object : empty, r.path_of("motion"), r.canonical_slot("motion"), r.units());
    w.motion = read_motion(m, true);
    m.finish();
    r.finish();
  } else if (form == WallForm::World) {
    w.adhesion = r.boolean("adhesion");
    w.active = r.boolean("active");
    w.material = int(r.integer("material", {}, non_negative()));
    const json* object = r.object("motion", true);
    ObjectReader m(*object, r.path_of("motion"), r.canonical_slot("motion"), r.units());
    w.motion = read_motion(m, false);
  } else {
    // Snapshot: at rest at its pose; `velocity` is not read (a snapshot's world is motionless)
    w.active = r.boolean("active", true);
  }
}

}  // namespace ff::io
