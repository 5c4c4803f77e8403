#include "core/cases/scene.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/io/run_folder.hpp"

namespace ff::cases {

Engine make_engine(World world, const io::CommonSpec& common) {
  const model::TimestepBound bound = ff::timestep_bound(world, common.slots);
  const EngineOptions options = io::engine_options(common, bound);
  if (options.dt > bound.dt_critical && !common.timestep.force) {
    std::ostringstream s;
    s << "dt = " << options.dt << " s is above the stability bound " << bound.dt_critical << " s ("
      << bound.controlling << ", " << (bound.modes.empty() ? "" : "see `fineflow timestep`")
      << "); lower it or set timestep.force = true";
    throw io::CaseError("$.timestep.dt", s.str());
  }
  return Engine(std::move(world), common.slots, options);
}

namespace {
std::string stage_name(int index) {
  char b[16];
  std::snprintf(b, sizeof b, "t%04d", index);
  return b;
}
}  // namespace

RunSummary run_scene(const io::SceneCase& scene, io::RunFolder& folder, io::RunRecord& record) {
  Engine engine = make_engine(scene.world, scene.common);
  const double dt = engine.dt();
  const std::int64_t total = std::int64_t(std::ceil(scene.duration / dt - 1e-9));
  const double interval = scene.common.output.interval;
  const std::int64_t every = interval > 0.0 ? std::max<std::int64_t>(1, std::llround(interval / dt)) : total;
  record.data()["dt"] = dt;
  record.data()["dt_critical"] = engine.bound().dt_critical;
  record.data()["particles"] = engine.world().particles.size();
  record.data()["total_steps"] = total;
  record.write();

  RunSummary summary;
  int index = 0;
  summary.stages.push_back(stage_name(index));
  folder.write_stage(engine, stage_name(index++));
  folder.append_series(engine);
  io::Progress progress("scene", total, engine.world().particles.size(), scene.common.output.progress_seconds);
  const double start = progress.elapsed();
  for (std::int64_t s = 1; s <= total; ++s) {
    engine.step();
    if (s % every == 0 && s != total) {
      summary.stages.push_back(stage_name(index));
      folder.write_stage(engine, stage_name(index++));
      folder.append_series(engine);
    }
    progress.update(s, engine.time());
  }
  folder.append_series(engine);
  summary.stages.push_back("final");
  folder.write_stage(engine, "final");
  progress.finish(total, engine.time());
  summary.steps = total;
  summary.simulated_time = engine.time();
  summary.wall_seconds = progress.elapsed() - start;
  summary.particle_steps_per_second =
      summary.wall_seconds > 0 ? double(total) * double(engine.world().particles.size()) / summary.wall_seconds : 0.0;
  return summary;
}

}  // namespace ff::cases
