#include "core/cases/scene.hpp"

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <map>
#include <sstream>

#include "core/cases/powder_case.hpp"
#include "core/io/json_shapes.hpp"
#include "core/io/run_folder.hpp"

namespace ff::cases {

Engine scene_engine(const SceneCase& scene) {
  try {
    return make_engine(scene.world, scene.common);
  } catch (const OverlapError& e) {
    // the lower index first, whatever order the engine found them in
    const std::int64_t first = e.b >= 0 ? std::min(e.a, e.b) : e.a;
    const std::string other = e.b >= 0 ? "$.particles[" + std::to_string(std::max(e.a, e.b)) + "]"
                                       : "$.walls[" + std::to_string(e.wall) + "]";
    std::ostringstream s;
    s << "overlaps " << other << " by " << e.overlap << " m, more than engine.overlap_tolerance = "
      << scene.common.overlap_tolerance << " x the smaller radius";
    throw InputError("$.particles[" + std::to_string(first) + "]", s.str());
  }
}

std::string scene_stage(int index) {
  char b[16];
  std::snprintf(b, sizeof b, "t%04d", index);
  return b;
}

World initial_world(const SceneCase& scene) { return scene.world; }

PlannedSteps planned_steps(const SceneCase& scene, const World& initial, double dt) {
  PlannedSteps plan;
  plan.add("scene", scene.duration, dt, double(initial.particles.size()));
  return plan;
}

RunSummary run(const SceneCase& scene, io::RunFolder& folder, io::RunRecord& record, const RunControl&) {
  const auto start = Clock::now();
  Engine engine = scene_engine(scene);
  const double dt = engine.dt();
  const std::int64_t total = std::int64_t(std::ceil(scene.duration / dt - 1e-9));
  const double interval = scene.common.output.interval;
  const std::int64_t every = interval > 0.0 ? std::max<std::int64_t>(1, std::llround(interval / dt)) : total;
  record_engine(record, engine);
  record.data()["total_steps"] = total;
  record.write();

  // the stages go into run.json as they are written, as the other case types' do
  StageLog log(folder, record, RunControl{}, start);
  int index = 0;
  log.write(engine, scene_stage(index++));
  io::Progress progress("scene", total, engine.world().particles.size(), scene.common.output.progress_seconds);
  for (std::int64_t s = 1; s <= total; ++s) {
    engine.step();
    if (s % every == 0 && s != total) log.write(engine, scene_stage(index++));
    progress.update(s, engine.time());
  }
  log.write(engine, kFinalStage);
  progress.finish(total, engine.time());
  return summarise(engine, log);
}

SceneCase SceneCase::read(ObjectReader& root) {
  SceneCase s;
  s.common = read_common(root, kType);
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
      if (list->empty()) throw InputError(root.path_of("species"), "must list at least one species");
      for (std::size_t i = 0; i < list->size(); ++i) {
        json entry;
        ObjectReader r((*list)[i], root.path_of("species[" + std::to_string(i) + "]"), entry);
        const std::string name = r.text("name");
        const std::string material = r.text("material", materials.begin()->first);
        find_material(materials, material, r.path_of("material"));
        if (species_index.count(name) || std::any_of(entries.begin(), entries.end(), [&](auto& e) { return e.first == name; }))
          throw InputError(r.path_of("name"), "species \"" + name + "\" is defined twice");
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
        throw InputError(r.path_of("hi"), "must exceed domain.lo on every axis");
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
      if (it == species_index.end()) throw InputError(r.path_of("species"), "unknown species \"" + sp + "\"");
      const double density = r.number("density", Dimension::Density, world.species[it->second].density, positive());
      Vec3 x = r.vector("position", Dimension::Length);
      const Vec3 v = r.vector("velocity", Dimension::Velocity, Vec3::Zero());
      const Vec3 w = r.vector("angular_velocity", Dimension::AngularVelocity, Vec3::Zero());
      for (int k = 0; k < 3; ++k)
        if (world.box.periodic[k] ? (x[k] < world.box.lo[k] || x[k] >= world.box.hi[k])
                                  : (x[k] < world.box.lo[k] || x[k] > world.box.hi[k]))
          throw InputError(r.path_of("position"), std::string("lies outside the ") +
                                                     (world.box.periodic[k] ? "periodic" : "non-periodic") +
                                                     " domain along axis " + std::to_string(k) +
                                                     " (domain.lo to domain.hi)");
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
        // the shared wall shape in its case-file form: units, defaults, material by name
        json entry;
        ObjectReader r((*list)[i], root.path_of("walls[" + std::to_string(i) + "]"), entry);
        Wall wall;
        io::read_wall(r, io::WallForm::CaseFile, wall, {int(i), &wall_material_index});
        world.walls.push_back(wall);
        canon.push_back(entry);
      }
  }
  return s;
}


}  // namespace ff::cases
