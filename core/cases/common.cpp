#include "core/cases/common.hpp"

#include <cmath>

#include "core/io/json_shapes.hpp"


namespace ff::cases {

namespace {

model::Laws read_model(ObjectReader& root) {
  model::Laws laws;
  json& canon = root.canonical_slot("model");
  const json* object = root.object("model", false);
  const json empty = json::object();
  ObjectReader r(object ? *object : empty, root.path_of("model"), canon);
  const bool viscel = r.text("profile", "paper", {"paper", "yade_viscel"}) == "yade_viscel";
  laws.profile = viscel ? model::Profile::yade_viscel : model::Profile::paper;
  laws.normal = r.text("normal", "linear_spring_dashpot", {"linear_spring_dashpot", "none"}) != "none";
  laws.tangential = r.text("tangential", "incremental_coulomb", {"incremental_coulomb", "none"}) != "none";
  // YADE's ViscEl law has neither rolling resistance nor vdW: the profile turns them off
  laws.rolling = r.text("rolling", viscel ? "none" : "spring_slider", {"spring_slider", "none"}) != "none";
  laws.adhesion = r.text("adhesion", viscel ? "none" : "vdw_ramp", {"vdw_ramp", "none"}) != "none";
  if (const char* law = model::viscel_conflict(laws)) throw InputError(r.path_of(law), model::kViscelRule);
  r.finish();
  return laws;
}

// a material's own keys are the shared shape's (io::read_material); the names, the default
// "steel" and the lookup are the case file's
model::Material read_material(const json& object, const std::string& name, const std::string& path,
                              json& canon) {
  ObjectReader r(object, path, canon);
  return io::read_material(r, name);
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
  if (object->empty()) throw InputError(root.path_of("materials"), "must define at least one material");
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
    throw InputError(path, "unknown material \"" + name + "\" (defined: " + known + ")");
  }
  return it->second;
}

std::int64_t PlannedSteps::total() const {
  std::int64_t n = 0;
  for (const auto& phase : phases) n += phase.second;
  return n;
}

void PlannedSteps::add(const std::string& phase, double seconds, double dt, double particles) {
  const auto n = std::int64_t(std::ceil(seconds / dt - 1e-9));
  phases.emplace_back(phase, n);
  particle_steps += double(n) * particles;
}

CommonSpec read_common(ObjectReader& root, const std::string& case_type) {
  CommonSpec c;
  c.case_type = case_type;
  c.name = root.text("name", case_type);
  c.seed = root.integer("seed", 1, non_negative());
  c.laws = read_model(root);
  {
    const json* object = root.object("timestep", false);
    const json empty = json::object();
    ObjectReader r(object ? *object : empty, root.path_of("timestep"), root.canonical_slot("timestep"));
    if (r.has("dt") && r.has("safety"))
      throw InputError(r.path(), "give either dt or safety, not both");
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
    c.output.contacts = r.boolean("contacts", false);
    c.output.progress_seconds = r.number("progress_seconds", Dimension::Time, 2.0, positive());
    r.finish();
    // Like every output key it enters the canonical form, but only when on: off is written
    // nowhere, so the cases made before the key keep their ids.
    if (!c.output.contacts) root.canonical_slot("output").erase("contacts");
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
  const model::TimestepBound bound = ff::timestep_bound(world, common.laws);
  const EngineOptions options = engine_options(common, bound);
  const std::string refusal = timestep_refusal(options.dt, bound, common.timestep.force);
  if (!refusal.empty()) throw InputError("$.timestep.dt", refusal);
  return Engine(std::move(world), common.laws, options);
}

void record_engine(io::RunRecord& record, const Engine& engine) {
  record.data()["dt"] = engine.dt();
  record.data()["dt_critical"] = engine.bound().dt_critical;
  record.data()["particles"] = engine.world().particles.size();
  record.data()["threads"] = engine.threads_wanted();
}

}  // namespace ff::cases
