#include "core/cases/spreading.hpp"

#include <cmath>
#include <cstdio>
#include <random>

#include "core/cases/packing.hpp"
#include "core/cases/powder_case.hpp"

namespace ff::cases {

namespace {
Wall box_wall(const std::string& name, const Vec3& lo, const Vec3& hi, int material) {
  Wall w;
  w.name = name;
  w.type = WallType::Box;
  w.center = 0.5 * (lo + hi);
  w.half_extents = 0.5 * (hi - lo);
  w.material = material;
  w.adhesion = false;  // MODEL.md: no vdW between particles and the blade or the container
  return w;
}
}  // namespace

World spreading_world(const io::SpreadingCase& c) {
  const double L = c.pile_length, W = c.width, t = c.blade_thickness, margin = 2.0 * c.powder.d_max;
  PeriodicBox box;
  box.lo = Vec3(-t - margin, 0.0, 0.0);
  box.hi = Vec3(c.bed_length, W, c.blade_height + margin);
  box.periodic = {false, true, false};
  World world = powder_world(c.powder, box);

  std::mt19937_64 rng(std::uint64_t(c.common.seed));
  const Mixture mix = mix_powders(c.powder.coarse, c.powder.fine, c.powder.fine_fraction,
                                  c.pile_volume_factor * L * L * L, rng);
  std::vector<double> radii(mix.diameters.size());
  for (std::size_t i = 0; i < radii.size(); ++i) radii[i] = 0.5 * mix.diameters[i];
  const auto x = insert_without_overlap(radii, Vec3(0.0, 0.0, 0.0), Vec3(L, W, c.insertion_height), box, rng);
  add_particles(world, mix.diameters, mix.species, x);

  const int m = c.powder.wall_material;
  Wall bed;
  bed.name = "bed";
  bed.type = WallType::Plane;
  bed.point = Vec3::Zero();
  bed.normal = Vec3::UnitZ();
  bed.material = m;
  bed.adhesion = true;  // MODEL.md: the bed is a wall of infinite radius with vdW
  world.walls.push_back(bed);
  // the boxes span more than the periodic width, so no particle sees an edge along y
  world.walls.push_back(box_wall("blade", Vec3(-t, -0.5 * W, c.blade_gap), Vec3(0.0, 1.5 * W, c.blade_height), m));
  world.walls.push_back(box_wall("gap_closure", Vec3(-t, -0.5 * W, -margin), Vec3(0.0, 1.5 * W, c.blade_gap), m));
  Wall front;
  front.name = "front_wall";
  front.type = WallType::Plane;
  front.point = Vec3(L, 0.0, 0.0);
  front.normal = -Vec3::UnitX();
  front.material = m;
  front.adhesion = false;
  world.walls.push_back(front);
  return world;
}

void start_blade(World& world, const io::SpreadingCase& c) {
  world.walls[wall_index(world, "front_wall")].active = false;
  world.walls[wall_index(world, "gap_closure")].active = false;
  Wall& blade = world.walls[wall_index(world, "blade")];
  blade.motion.velocity = Vec3(c.blade_speed, 0.0, 0.0);
  blade.motion.start = world.time;
  blade.motion.end = world.time + c.max_travel / c.blade_speed;
}

RunSummary run_spreading(const io::SpreadingCase& c, io::RunFolder& folder, io::RunRecord& record,
                         const RunControl& control) {
  const auto start = Clock::now();
  Engine engine = start_engine(control.resume ? World{} : spreading_world(c), c.common, control);
  const std::size_t n = engine.world().particles.size();
  StageLog log(folder, record, control);
  json state = control.resume ? control.resume->runner
                              : json{{"phase", "deposition"}, {"t0", engine.time()}, {"s0", engine.steps()}};
  if (!control.resume) {
    record.data()["dt"] = engine.dt();
    record.data()["dt_critical"] = engine.bound().dt_critical;
    record.data()["particles"] = n;
    std::int64_t fines = 0;
    for (int sp : engine.world().particles.species) fines += sp == 1;
    record.data()["fine_particles"] = fines;
    record.write();
    std::fprintf(stderr, "spreading: %zu particles (%lld fine), dt = %.3g s\n", n, static_cast<long long>(fines),
                 engine.dt());
    log.write(engine, "inserted");
  }

  if (state["phase"] == "deposition") {
    settle_phase(engine, c.deposition, "pile", c.common.output.progress_seconds, record, log, state);
    log.write(engine, "deposited");
    if (c.stop_after_deposition) {
      record.data()["end_reason"] = "stop after deposition";
      return summarise(engine, start, log);
    }
    start_blade(engine.world(), c);
    engine.walls_changed();
    state = {{"phase", "spreading"}, {"t0", engine.time()}, {"s0", engine.steps()}, {"next_stage", 1}};
  }

  const double t_start = state["t0"].get<double>();
  const std::int64_t s0 = state["s0"].get<std::int64_t>();
  const std::int64_t total = std::int64_t(std::ceil(c.max_travel / c.blade_speed / engine.dt()));
  const int check_every = 100;
  io::Progress progress("spreading", total, n, c.common.output.progress_seconds);
  int next_stage = state["next_stage"].get<int>();
  std::string end_reason = "maximum travel";
  // checks come before each step, so a run resumed at any step boundary checks as the original
  for (;;) {
    const std::int64_t s = engine.steps() - s0;
    if (s > 0 && (s % check_every == 0 || s >= total)) {
      const double travel = c.blade_speed * (engine.time() - t_start);
      while (next_stage <= c.stages && travel >= next_stage * c.stage_spacing)
        log.write(engine, "blade_" + std::to_string(next_stage++));
      progress.update(s, engine.time());
      const Particles& p = engine.world().particles;
      bool ahead = false;
      for (std::size_t i = 0; i < p.size() && !ahead; ++i)
        ahead = p.x[i].x() > travel && p.x[i].x() - p.radius[i] < travel + c.ahead_window;
      if (!ahead) {
        end_reason = "no particle ahead of the blade";
        break;
      }
      if (s >= total) break;
    }
    engine.step();
    log.after_step(engine, [&] {
      return json{{"phase", "spreading"}, {"t0", t_start}, {"s0", s0}, {"next_stage", next_stage}};
    });
  }
  progress.finish(engine.steps() - s0, engine.time());
  const double travel = c.blade_speed * (engine.time() - t_start);
  record.data()["end_reason"] = end_reason;
  record.data()["blade_travel"] = travel;
  log.write(engine, "final");
  std::fprintf(stderr, "spreading: ended (%s) at blade travel %.4g m\n", end_reason.c_str(), travel);
  return summarise(engine, start, log);
}

}  // namespace ff::cases
