#include "core/io/checkpoint.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>

#include "core/io/file_write.hpp"
#include "core/io/json_shapes.hpp"
#include "fineflow_version.hpp"

namespace ff::io {

namespace {
json history_json(const std::vector<std::pair<std::uint64_t, model::ContactHistory>>& h) {
  json out = json::array();
  for (const auto& [key, c] : h)
    out.push_back({key, c.shear.x(), c.shear.y(), c.shear.z(), c.rolling.x(), c.rolling.y(), c.rolling.z()});
  return out;
}
std::vector<std::pair<std::uint64_t, model::ContactHistory>> history_of(const json& j) {
  std::vector<std::pair<std::uint64_t, model::ContactHistory>> out;
  for (const auto& e : j) {
    model::ContactHistory c;
    c.shear = Vec3(e.at(1).get<double>(), e.at(2).get<double>(), e.at(3).get<double>());
    c.rolling = Vec3(e.at(4).get<double>(), e.at(5).get<double>(), e.at(6).get<double>());
    out.emplace_back(e.at(0).get<std::uint64_t>(), c);
  }
  return out;
}
}  // namespace

void write_checkpoint(const std::string& file, const Checkpoint& c) {
  const Particles& p = c.world.particles;
  json j;
  j["format"] = "fineflow-checkpoint";
  j["version"] = kCheckpointVersion;
  j["case_id"] = c.case_id;
  j["code_commit"] = c.code_commit;
  j["runner"] = c.runner;
  j["stages"] = c.stages;
  j["record"] = c.record;
  j["time"] = c.world.time;
  j["gravity"] = vec3_json(c.world.gravity);
  j["walls"] = json::array();
  for (const Wall& w : c.world.walls) j["walls"].push_back(wall_json(w, WallForm::State));
  json& jp = j["particles"];
  jp["id"] = p.id;
  jp["species"] = p.species;
  jp["radius"] = p.radius;
  jp["mass"] = p.mass;
  jp["inv_mass"] = p.inv_mass;
  jp["inv_inertia"] = p.inv_inertia;
  for (const auto& [name, field] : {std::pair{"x", &p.x}, {"v", &p.v}, {"w", &p.w}, {"f", &p.f}, {"t", &p.t}}) {
    json a = json::array();
    for (const Vec3& v : *field) a.push_back(vec3_json(v));
    jp[name] = a;
  }
  const EngineCheckpoint& e = c.engine;
  j["engine"] = {{"steps", e.steps},
                 {"rebuilds", e.rebuilds},
                 {"dissipated", {e.tally.normal_dashpot, e.tally.shear_dashpot, e.tally.sliding,
                                 e.tally.rolling, e.tally.wall_work}},
                 {"pair_history", history_json(e.pair_history)},
                 {"wall_history", history_json(e.wall_history)}};
  write_atomically(file, j.dump(-1, ' ', false, json::error_handler_t::replace) + '\n', "checkpoint");
}

Checkpoint read_checkpoint(const std::string& file, const std::string& expected_case_id, World world) {
  const json j = load_json_file(file);
  Checkpoint c;
  try {
    if (j.value("format", "") != "fineflow-checkpoint") throw InputError(file, "not a fineflow checkpoint");
    if (j.value("version", -1) != kCheckpointVersion)
      throw InputError(file, "checkpoint version " + j.value("version", json(nullptr)).dump() +
                                " is not supported (this build reads version " + std::to_string(kCheckpointVersion) + ")");
    c.case_id = j.at("case_id").get<std::string>();
    if (c.case_id != expected_case_id)
      throw InputError(file, "belongs to case " + c.case_id + ", not to this run folder's case " + expected_case_id);
    c.code_commit = j.at("code_commit").get<std::string>();
    if (c.code_commit != FINEFLOW_GIT_COMMIT)
      throw InputError(file, "was written by code " + c.code_commit + ", this build is " + FINEFLOW_GIT_COMMIT +
                                "; a resumed run is exact only with the same code: rerun the case instead");
    c.runner = j.at("runner");
    c.stages = j.at("stages").get<std::vector<std::string>>();
    c.record = j.at("record");
    world.time = j.at("time").get<double>();
    // the shared shape readers name the JSON path in the file: "FILE: $.walls[1].velocity"
    const std::string root = file + ": $";
    world.gravity = read_vec3(j.at("gravity"), root + ".gravity");
    const json& walls = j.at("walls");
    if (walls.size() != world.walls.size()) throw InputError(file, "holds " + std::to_string(walls.size()) + " walls, the case has " + std::to_string(world.walls.size()));
    for (std::size_t k = 0; k < walls.size(); ++k) {
      json scratch;
      ObjectReader r(walls[k], root + ".walls[" + std::to_string(k) + "]", scratch, Units::si_only);
      read_wall(r, WallForm::State, world.walls[k]);
    }
    const json& jp = j.at("particles");
    Particles& p = world.particles;
    p.id = jp.at("id").get<std::vector<std::int64_t>>();
    p.species = jp.at("species").get<std::vector<int>>();
    p.radius = jp.at("radius").get<std::vector<double>>();
    p.mass = jp.at("mass").get<std::vector<double>>();
    p.inv_mass = jp.at("inv_mass").get<std::vector<double>>();
    p.inv_inertia = jp.at("inv_inertia").get<std::vector<double>>();
    for (const auto& [name, field] : {std::pair{"x", &p.x}, {"v", &p.v}, {"w", &p.w}, {"f", &p.f}, {"t", &p.t}}) {
      *field = read_vec3_list(jp.at(name), root + ".particles." + name);
      if (field->size() != p.id.size()) throw InputError(file, std::string("particles.") + name + " has the wrong length");
    }
    for (auto* v : {&p.radius, &p.mass, &p.inv_mass, &p.inv_inertia})
      if (v->size() != p.id.size()) throw InputError(file, "particle arrays differ in length");
    if (p.species.size() != p.id.size()) throw InputError(file, "particle arrays differ in length");
    const json& e = j.at("engine");
    c.engine.steps = e.at("steps").get<std::int64_t>();
    c.engine.rebuilds = e.at("rebuilds").get<std::int64_t>();
    const auto d = e.at("dissipated").get<std::vector<double>>();
    if (d.size() != 5) throw InputError(file, "engine.dissipated must hold 5 values");
    c.engine.tally = {d[0], d[1], d[2], d[3], d[4]};
    c.engine.pair_history = history_of(e.at("pair_history"));
    c.engine.wall_history = history_of(e.at("wall_history"));
  } catch (const json::exception& ex) {
    throw InputError(file, std::string("corrupt checkpoint: ") + ex.what());
  }
  c.world = std::move(world);
  return c;
}

Checkpointer::Checkpointer(std::string file, std::string case_id, double interval_seconds, std::int64_t every_steps)
    : file_(std::move(file)), case_id_(std::move(case_id)), interval_(interval_seconds), every_steps_(every_steps) {}

bool Checkpointer::due(bool at_rebuild, std::int64_t step) const {
  if (!enabled() || !at_rebuild) return false;
  const bool by_steps = every_steps_ > 0 && (last_step_ < 0 || step - last_step_ >= every_steps_);
  return by_steps || (interval_ > 0.0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - last_).count() >= interval_);
}

void Checkpointer::write(const World& world, const EngineCheckpoint& engine, const json& runner,
                         const std::vector<std::string>& stages, const json& record) {
  const auto now = std::chrono::steady_clock::now();
  Checkpoint c;
  c.case_id = case_id_;
  c.code_commit = FINEFLOW_GIT_COMMIT;
  c.runner = runner;
  c.stages = stages;
  c.record = record;
  c.world = world;
  c.engine = engine;
  write_checkpoint(file_, c);
  last_ = now;
  last_step_ = engine.steps;
  ++written_;
}

}  // namespace ff::io
