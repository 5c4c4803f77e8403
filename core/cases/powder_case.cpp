#include "core/cases/powder_case.hpp"

#include <cstdio>
#include <stdexcept>

namespace ff::cases {

World powder_world(const io::PowderSpec& powder, const PeriodicBox& box) {
  World world;
  world.species = powder.species;
  world.wall_materials = powder.wall_materials;
  world.gravity = powder.gravity;
  world.box = box;
  return world;
}

void add_particles(World& world, const std::vector<double>& diameters, const std::vector<int>& species,
                   const std::vector<Vec3>& positions) {
  for (std::size_t i = 0; i < diameters.size(); ++i) {
    const model::Material& m = world.species.at(species[i]);
    world.particles.add(std::int64_t(i), species[i], 0.5 * diameters[i], m.density, positions[i],
                        Vec3::Zero(), Vec3::Zero());
  }
}

int wall_index(const World& world, const std::string& name) {
  for (std::size_t k = 0; k < world.walls.size(); ++k)
    if (world.walls[k].name == name) return int(k);
  throw std::logic_error("no wall named " + name);
}

Engine start_engine(World initial, const io::CommonSpec& common, const RunControl& control) {
  if (!control.resume) return make_engine(std::move(initial), common);
  const model::TimestepBound bound = ff::timestep_bound(control.resume->world, common.slots);
  return Engine(control.resume->world, common.slots, io::engine_options(common, bound), control.resume->engine);
}

StageLog::StageLog(io::RunFolder& folder, io::RunRecord& record, const RunControl& control)
    : folder_(folder), record_(record), checkpointer_(control.checkpointer) {
  if (control.resume) stages_ = control.resume->stages;
}

void StageLog::after_step(const Engine& engine, const std::function<json()>& state) {
  if (checkpointer_ && checkpointer_->due(engine)) checkpointer_->write(engine, state(), stages_, record_.data());
}

void StageLog::write(const Engine& engine, const std::string& stage) {
  folder_.write_stage(engine, stage);
  folder_.append_series(engine);
  stages_.push_back(stage);
  record_.data()["stages"] = stages_;
  record_.write();
}

SettleResult settle_phase(Engine& engine, const io::DepositionSpec& spec, const std::string& phase,
                          double progress_seconds, io::RunRecord& record, StageLog& log, const json& state) {
  const double t0 = state.at("t0").get<double>();
  const SettleResult r =
      settle_from(engine, spec.ke_threshold, spec.min_time, spec.max_time, 200, progress_seconds, t0,
                  state.at("s0").get<std::int64_t>(), [&] { log.after_step(engine, [&] { return state; }); });
  record.data()["deposition"][phase] = {{"settled", r.settled},
                                        {"mean_kinetic_energy", r.mean_kinetic_energy},
                                        {"threshold", spec.ke_threshold},
                                        {"time", engine.time() - t0},
                                        {"steps", r.steps}};
  record.write();
  if (!r.settled)
    std::fprintf(stderr,
                 "fineflow: warning: %s did not settle: mean kinetic energy %.3g J per particle is above "
                 "deposition.ke_threshold %.3g J after deposition.max_time %.3g s; recorded as settled: false\n",
                 phase.c_str(), r.mean_kinetic_energy, spec.ke_threshold, spec.max_time);
  return r;
}

RunSummary summarise(const Engine& engine, Clock::time_point start, const StageLog& log) {
  const double wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  RunSummary s;
  s.steps = engine.steps();
  s.simulated_time = engine.time();
  s.wall_seconds = wall_seconds;
  s.particle_steps_per_second =
      wall_seconds > 0 ? double(s.steps) * double(engine.world().particles.size()) / wall_seconds : 0.0;
  s.stages = log.stages();
  return s;
}

}  // namespace ff::cases
