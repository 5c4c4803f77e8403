#include "core/io/case_file.hpp"

#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <random>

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


// --- the powder case types (spreading, repose, adhesion) -------------------------------------

// A sub-object read with its own reader; absent means all defaults.
struct SubObject {
  const json empty = json::object();
  const json* object;
  ObjectReader reader;
  SubObject(ObjectReader& parent, const std::string& key)
      : object(parent.object(key, false)),
        reader(object ? *object : empty, parent.path_of(key), parent.canonical_slot(key)) {}
};

cases::Psd read_psd(ObjectReader& parent, const std::string& key, const std::string& fallback) {
  json& canon = parent.canonical_slot(key);
  const std::string path = parent.path_of(key);
  cases::Psd psd;
  const json* object = parent.has_object(key) ? parent.object(key, false) : nullptr;
  if (object) {
    // an inline table, as the canonical form writes it: bins [d_min, d_max, mass_fraction] in SI
    json entry;
    ObjectReader r(*object, path, entry);
    psd.name = r.text("name", "inline");
    const json* bins = r.array("bins", true);
    double total = 0.0;
    for (std::size_t i = 0; i < bins->size(); ++i) {
      const json& b = (*bins)[i];
      const std::string bp = path + ".bins[" + std::to_string(i) + "]";
      if (!b.is_array() || b.size() != 3 || !b[0].is_number() || !b[1].is_number() || !b[2].is_number())
        throw CaseError(bp, "must be [d_min, d_max, mass_fraction] numbers in SI units");
      const double a = b[0], c = b[1], w = b[2];
      if (!(a > 0.0 && c >= a && w >= 0.0)) throw CaseError(bp, "need 0 < d_min <= d_max and mass_fraction >= 0");
      if (w > 0.0) psd.bins.push_back({a, c, w});
      total += w;
    }
    if (psd.bins.empty()) throw CaseError(path + ".bins", "must hold at least one bin with mass");
    if (std::abs(total - 1.0) > 5e-3) throw CaseError(path + ".bins", "mass fractions sum to " + std::to_string(total) + ", allowed 1 within 0.005");
    for (auto& b : psd.bins) b.mass_fraction /= total;
    r.finish();
  } else {
    const std::string name = parent.text(key, fallback);
    const bool is_path = name.find('/') != std::string::npos || name.ends_with(".csv");
    const std::string file = is_path ? name : data_dir() + "/psd/" + name + ".csv";
    try {
      psd = cases::load_psd(file);
    } catch (const std::exception& e) {
      throw CaseError(path, std::string(e.what()) + " (give a shipped table: baseline, fines, pda, pda45, pdb, pdc; a .csv path; or {name, bins})");
    }
    psd.name = is_path ? file : name;
  }
  canon = json::object();
  canon["name"] = psd.name;
  canon["bins"] = json::array();
  for (const auto& b : psd.bins) canon["bins"].push_back({b.d_min, b.d_max, b.mass_fraction});
  return psd;
}

double sphere_volume(double d) { return std::numbers::pi / 6.0 * d * d * d; }

PowderSpec read_powder(ObjectReader& root, const std::string& default_coarse, bool fines_allowed,
                       const Vec3& default_gravity = Vec3(0.0, 0.0, -9.81)) {
  PowderSpec p;
  const auto materials = read_materials(root);
  SubObject powders(root, "powders");
  std::string coarse_material, fine_material;
  {
    SubObject c(powders.reader, "coarse");
    p.coarse = read_psd(c.reader, "psd", default_coarse);
    coarse_material = c.reader.text("material", materials.begin()->first);
    find_material(materials, coarse_material, c.reader.path_of("material"));
    c.reader.finish();
  }
  {
    SubObject f(powders.reader, "fine");
    p.fine = read_psd(f.reader, "psd", "fines");
    fine_material = f.reader.text("material", materials.begin()->first);
    find_material(materials, fine_material, f.reader.path_of("material"));
    f.reader.finish();
  }
  powders.reader.finish();
  p.fine_fraction = root.number("fine_fraction", Dimension::Dimensionless, 0.0, {0.0, 1.0, false, true});
  if (!fines_allowed && p.fine_fraction > 0.0)
    throw CaseError(root.path_of("fine_fraction"), "must be 0 for this case type");
  for (const auto& [name, material] : {std::pair{"coarse", coarse_material}, std::pair{"fine", fine_material}}) {
    model::Material m = find_material(materials, material, root.path_of("powders"));
    m.name = name;
    p.species.push_back(m);
  }
  for (const auto& [name, m] : materials) p.wall_materials.push_back(m);
  const std::string wall = root.text("wall_material", materials.begin()->first);
  find_material(materials, wall, root.path_of("wall_material"));
  p.wall_material = int(std::distance(materials.begin(), materials.find(wall)));
  p.gravity = root.vector("gravity", Dimension::Acceleration, default_gravity);
  p.d50 = p.coarse.d50();
  for (const auto* t : {&p.coarse, &p.fine})
    for (const auto& b : t->bins) p.d_max = std::max(p.d_max, b.d_max);
  return p;
}

DepositionSpec read_deposition(ObjectReader& root, double default_threshold) {
  DepositionSpec d;
  SubObject o(root, "deposition");
  ObjectReader& r = o.reader;
  d.insertion_fraction = r.number("insertion_fraction", Dimension::Dimensionless, 0.2, {0.0, 0.3, true, false});
  d.ke_threshold = r.number("ke_threshold", Dimension::Energy, default_threshold, positive());
  d.min_time = r.number("min_time", Dimension::Time, 2e-3, non_negative());
  d.max_time = r.number("max_time", Dimension::Time, 0.3, positive());
  if (d.max_time <= d.min_time) throw CaseError(r.path_of("max_time"), "must exceed deposition.min_time");
  r.finish();
  return d;
}

std::string read_scale(ObjectReader& root) {
  return root.text("scale", "quick", {"smoke", "quick", "paper"});
}

// STUDY.md: a smaller scale shrinks the domain, never the physics. The spreading pile's side
// relative to the paper's L = W = 1400 um; the cost grows about as its fifth power (particles
// ~ L^3, blade travel ~ L^2 at a fixed gap), so quick is sized for the whole quick study to run
// in about half an hour on 2 cores (docs/case_files.md).
double spreading_scale(const std::string& scale) {
  return scale == "paper" ? 1.0 : scale == "quick" ? 0.35 : 0.25;
}
// The repose cylinder's radius relative to the paper's 800 um (smoke has its own size).
double repose_scale(const std::string& scale) { return scale == "paper" ? 1.0 : 0.5; }

SpreadingCase read_spreading(ObjectReader& root) {
  SpreadingCase s;
  s.common = read_common(root, "spreading");
  s.scale = read_scale(root);
  s.powder = read_powder(root, "baseline", true);
  s.deposition = read_deposition(root, 1e-15);
  const double f = spreading_scale(s.scale);
  {
    SubObject o(root, "geometry");
    ObjectReader& r = o.reader;
    s.pile_length = r.number("pile_length", Dimension::Length, 1400e-6 * f, positive());
    s.width = r.number("width", Dimension::Length, 1400e-6 * f, positive());
    s.pile_volume_factor = r.number("pile_volume_factor", Dimension::Dimensionless, 0.40, {0.0, 0.6, true, false});
    if (s.width < 2.0 * s.powder.d_max)
      throw CaseError(r.path_of("width"), "must be at least twice the largest diameter (" + std::to_string(s.powder.d_max) + " m)");
    // the settled pile fits in the container only below random close packing
    s.insertion_height = s.pile_volume_factor * s.pile_length * s.pile_length * s.pile_length /
                         (s.deposition.insertion_fraction * s.pile_length * s.width);
    r.finish();
  }
  const double pile_volume = s.pile_volume_factor * std::pow(s.pile_length, 3);
  {
    SubObject o(root, "blade");
    ObjectReader& r = o.reader;
    s.blade_thickness = r.number("thickness", Dimension::Length, 100e-6, positive());
    s.blade_gap = r.number("gap", Dimension::Length, 3.0 * s.powder.d50, positive());
    s.blade_speed = r.number("speed", Dimension::Velocity, 0.025, positive());
    // tall enough never to be overtopped: above the insertion region
    s.blade_height = r.number("height", Dimension::Length, s.insertion_height + 2.0 * s.powder.d_max, positive());
    if (s.blade_height <= s.insertion_height)
      throw CaseError(r.path_of("height"), "must exceed the insertion height " + std::to_string(s.insertion_height) + " m, or the pile overtops the blade");
    r.finish();
  }
  // travel that lays the whole pile as a layer of mean solid fraction 0.25 over the gap height
  // (measured: a quick-scale pile at Psi = 0 is used up after 2.3x the travel at 0.5)
  const double expected_travel = pile_volume / (0.25 * s.blade_gap * s.width);
  {
    SubObject o(root, "spreading");
    ObjectReader& r = o.reader;
    s.stages = int(r.integer("stages", 6, {1.0, 99.0}));
    s.stage_spacing = r.number("stage_spacing", Dimension::Length, expected_travel / (s.stages + 1), positive());
    s.max_travel = r.number("max_travel", Dimension::Length, 2.0 * expected_travel + s.pile_length, positive());
    if (s.max_travel < s.stages * s.stage_spacing)
      throw CaseError(r.path_of("max_travel"), "must reach the last stage (stages x stage_spacing = " +
                                                   std::to_string(s.stages * s.stage_spacing) + " m)");
    s.stop_after_deposition = r.boolean("stop_after_deposition", false);
    s.comoving_threshold = r.number("comoving_threshold", Dimension::Dimensionless, 0.9, {0.0, 1.0, true, true});
    // a particle thrown far ahead rolls on by itself; the pile is what the blade pushes
    s.ahead_window = r.number("ahead_window", Dimension::Length, 2.0 * s.powder.d_max, positive());
    r.finish();
  }
  s.bed_length = s.pile_length + s.max_travel + 2.0 * s.powder.d_max;
  {
    SubObject o(root, "sampling");
    ObjectReader& r = o.reader;
    s.sampling_trailing_margin = r.number("trailing_margin", Dimension::Length, s.pile_length, non_negative());
    s.sampling_height = r.number("height", Dimension::Length, 2.0 * s.powder.d50, positive());
    r.finish();
  }
  return s;
}

ReposeCase read_repose(ObjectReader& root) {
  ReposeCase c;
  c.common = read_common(root, "repose");
  c.scale = read_scale(root);
  c.powder = read_powder(root, "baseline", true);
  c.deposition = read_deposition(root, 1e-15);
  const double f = repose_scale(c.scale);
  SubObject o(root, "cylinder");
  ObjectReader& r = o.reader;
  // smoke: the narrowest cylinder that holds a few particles across, a shallow fill
  const bool smoke = c.scale == "smoke";
  c.cylinder_radius = r.number("radius", Dimension::Length, smoke ? 320e-6 : 800e-6 * f, positive());
  // 9716 particles at the paper's radius (its Figure 5); the count scales with the volume
  const double ratio = c.cylinder_radius / 800e-6;
  c.particle_count = r.integer("particle_count", smoke ? 150 : std::llround(9716.0 * ratio * ratio * ratio), {1.0, 1e8});
  c.lift_speed = r.number("lift_speed", Dimension::Velocity, 0.01, positive());
  if (c.cylinder_radius < 2.0 * c.powder.d_max)
    throw CaseError(r.path_of("radius"), "must be at least twice the largest diameter");
  // expected solid volume from the tables' mean particle volume
  double solid = 0.0;
  {
    cases::PsdSampler sampler(c.powder.coarse);
    std::mt19937_64 rng(12345);
    for (int i = 0; i < 4000; ++i) solid += sphere_volume(sampler.draw(rng));
    solid *= double(c.particle_count) / 4000.0 / (1.0 - c.powder.fine_fraction);
  }
  const double area = std::numbers::pi * c.cylinder_radius * c.cylinder_radius;
  c.insertion_height = 1.2 * solid / (c.deposition.insertion_fraction * area);  // margin for sampling noise
  c.cylinder_height = r.number("height", Dimension::Length, c.insertion_height + 2.0 * c.powder.d_max, positive());
  if (c.cylinder_height <= c.insertion_height)
    throw CaseError(r.path_of("height"), "must exceed the insertion height " + std::to_string(c.insertion_height) + " m");
  r.finish();
  {
    SubObject a(root, "angle");
    ObjectReader& q = a.reader;
    c.bin_width = q.number("bin_width", Dimension::Length, c.powder.d50, positive());
    c.fit_low = q.number("fit_low", Dimension::Dimensionless, 0.1, {0.0, 1.0});
    c.fit_high = q.number("fit_high", Dimension::Dimensionless, 0.9, {0.0, 1.0});
    if (c.fit_high <= c.fit_low) throw CaseError(q.path_of("fit_high"), "must exceed angle.fit_low");
    q.finish();
  }
  c.domain_half_width = 6.0 * c.cylinder_radius;
  return c;
}

AdhesionCase read_adhesion(ObjectReader& root) {
  AdhesionCase c;
  c.common = read_common(root, "adhesion");
  c.scale = read_scale(root);
  c.mode = root.text("mode", "escape", {"escape", "tapoff"});
  // the escape test runs without gravity (STUDY.md Case 3a); W_g uses escape.reference_gravity
  const bool escape = c.mode == "escape";
  c.powder = read_powder(root, escape ? "fines" : "pda", false, escape ? Vec3::Zero() : Vec3(0.0, 0.0, -9.81));
  // a sparse layer of particles down to 5 um: a threshold at their scale (1 mm/s at 5 um ~ 2e-19 J)
  c.deposition = read_deposition(root, 1e-18);
  {
    SubObject o(root, "escape");
    ObjectReader& r = o.reader;
    json& canon = r.canonical_slot("radii");
    canon = json::array();
    if (const json* list = r.array("radii", false)) {
      for (std::size_t i = 0; i < list->size(); ++i) {
        json one;
        const json wrapped = {{"r", (*list)[i]}};
        ObjectReader item(wrapped, r.path_of("radii[" + std::to_string(i) + "]"), one);
        c.escape_radii.push_back(item.number("r", Dimension::Length, {}, positive()));
        canon.push_back(c.escape_radii.back());
      }
      if (c.escape_radii.size() < 2) throw CaseError(r.path_of("radii"), "must list at least 2 radii");
    } else {
      for (int i = 0; i < 12; ++i) {
        c.escape_radii.push_back(4e-6 * std::pow(10.0, i / 11.0));  // 4-40 um, log-spaced
        canon.push_back(c.escape_radii.back());
      }
    }
    c.refine_rounds = int(r.integer("refine_rounds", 2, {0.0, 10.0}));
    c.radii_per_round = int(r.integer("radii_per_round", 12, {2.0, 1000.0}));
    c.reference_gravity = r.number("reference_gravity", Dimension::Acceleration, 9.81, positive());
    c.escape_time = r.number("time", Dimension::Time, 0.05, positive());
    r.finish();
  }
  {
    SubObject o(root, "tapoff");
    ObjectReader& r = o.reader;
    const std::int64_t count = c.scale == "paper" ? 5000 : c.scale == "quick" ? 1000 : 100;
    c.particle_count = r.integer("particle_count", count, {1.0, 1e8});
    c.coverage = r.number("coverage", Dimension::Dimensionless, 0.15, {0.0, 0.5, true, false});
    c.tap_speed = r.number("tap_speed", Dimension::Velocity, 7e-3, positive());
    c.tap_time = r.number("tap_time", Dimension::Time, 2e-3, positive());
    r.finish();
  }
  return c;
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
  out.case_type = root.text("case_type", {}, {"scene", "spreading", "repose", "adhesion"});
  if (out.case_type == "scene") out.scene = read_scene(root);
  else if (out.case_type == "spreading") out.spreading = read_spreading(root);
  else if (out.case_type == "repose") out.repose = read_repose(root);
  else out.adhesion = read_adhesion(root);
  root.finish();
  out.case_id = hash_canonical(out.canonical);
  return out;
}

CaseFile load_case(const std::string& file) { return parse_case(load_json_file(file)); }

const CommonSpec& CaseFile::common() const {
  if (scene) return scene->common;
  if (spreading) return spreading->common;
  if (repose) return repose->common;
  return adhesion->common;
}

std::string data_dir() {
  if (const char* env = std::getenv("FINEFLOW_DATA")) return env;
  return FINEFLOW_DATA_DIR;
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

}  // namespace ff::io
