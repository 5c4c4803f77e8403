#include "core/cases/repose.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "core/cases/packing.hpp"
#include "core/cases/powder_case.hpp"
#include "core/model/sphere.hpp"

namespace ff::cases {

World initial_world(const ReposeCase& c) {
  const double R = c.cylinder_radius, half = c.domain_half_width;
  PeriodicBox box;
  box.lo = Vec3(-half, -half, 0.0);
  box.hi = Vec3(half, half, c.cylinder_height + 2.0 * c.powder.d_max);
  World world = powder_world(c.powder, box);

  // the particle count is the case's; coarse and fine drawn to the fine fraction
  std::mt19937_64 rng(std::uint64_t(c.common.seed));
  const PsdSampler coarse(c.powder.coarse), fine(c.powder.fine);
  std::vector<double> diameters;
  std::vector<int> species;
  double coarse_volume = 0.0, fine_volume = 0.0;
  for (std::int64_t i = 0; i < c.particle_count; ++i) {
    // a fine is drawn whenever the mixture's fine volume is below its share
    const bool as_fine = c.powder.fine_fraction > 0.0 &&
                         fine_volume < c.powder.fine_fraction * (coarse_volume + fine_volume);
    const double d = as_fine ? fine.draw(rng) : coarse.draw(rng);
    (as_fine ? fine_volume : coarse_volume) += model::sphere_volume_of_diameter(d);
    diameters.push_back(d);
    species.push_back(as_fine ? 1 : 0);
  }
  std::vector<double> radii(diameters.size());
  for (std::size_t i = 0; i < radii.size(); ++i) radii[i] = 0.5 * diameters[i];
  const Placement inside_cylinder = [R](Vec3& x, double r) { return std::hypot(x.x(), x.y()) <= R - r; };
  const auto x = refused_at("$.deposition.insertion_fraction", [&] {
    return insert_without_overlap(radii, Vec3(-R, -R, 0.0), Vec3(R, R, c.insertion_height), box, rng, 20000,
                                  inside_cylinder);
  });
  add_particles(world, diameters, species, x);

  Wall bed;
  bed.name = "bed";
  bed.type = WallType::Plane;
  bed.normal = Vec3::UnitZ();
  bed.material = c.powder.wall_material;
  bed.adhesion = true;
  world.walls.push_back(bed);
  Wall cylinder;
  cylinder.name = "cylinder";
  cylinder.type = WallType::Cylinder;
  cylinder.center = Vec3::Zero();
  cylinder.radius = R;
  cylinder.height = c.cylinder_height;
  cylinder.material = c.powder.wall_material;
  cylinder.adhesion = false;  // docs/model.md: no vdW with container walls
  world.walls.push_back(cylinder);
  return world;
}

RunSummary run(const ReposeCase& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control) {
  const auto start = Clock::now();
  Engine engine = start_engine(control.resume ? World{} : initial_world(c), c.common, control);
  const std::size_t n = engine.world().particles.size();
  StageLog log(folder, record, control, start);
  json state = control.resume ? control.resume->runner
                              : json{{"phase", "fill"}, {"t0", engine.time()}, {"s0", engine.steps()}};
  if (!control.resume) {
    record_engine(record, engine);
    record.write();
    std::fprintf(stderr, "repose: %zu particles, cylinder radius %.4g m, dt = %.3g s\n", n, c.cylinder_radius,
                 engine.dt());
    log.write(engine, ReposeStages::inserted);
  }
  if (state["phase"] == "fill") {
    settle_phase(engine, c.deposition, "fill", c.common.output.progress_seconds, record, log, state);
    log.write(engine, ReposeStages::filled);
    // lift until the bottom edge is one largest diameter above the top of the column
    double top = 0.0;
    const Particles& p = engine.world().particles;
    for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.x[i].z() + p.radius[i]);
    const double lift = top + c.powder.d_max;
    Wall& cylinder = engine.world().walls[wall_index(engine.world(), "cylinder")];
    cylinder.motion.velocity = Vec3(0.0, 0.0, c.lift_speed);
    cylinder.motion.start = engine.time();
    cylinder.motion.end = engine.time() + lift / c.lift_speed;
    engine.walls_changed();
    record.data()["lift_distance"] = lift;
    state = {{"phase", "lift"}, {"t0", engine.time()}, {"s0", engine.steps()}, {"lift", lift}};
  }
  if (state["phase"] == "lift") {
    const std::int64_t s0 = state["s0"].get<std::int64_t>();
    const std::int64_t steps = std::int64_t(std::ceil(state["lift"].get<double>() / c.lift_speed / engine.dt()));
    io::Progress progress("lift", steps, n, c.common.output.progress_seconds);
    while (engine.steps() - s0 < steps) {
      engine.step();
      log.after_step(engine, [&] { return state; });
      progress.update(engine.steps() - s0, engine.time());
    }
    progress.finish(steps, engine.time());
    log.write(engine, ReposeStages::lifted);
    // the cylinder is clear of the heap: remove it so it cannot touch a bouncing particle
    engine.world().walls[wall_index(engine.world(), "cylinder")].active = false;
    engine.walls_changed();
    state = {{"phase", "heap"}, {"t0", engine.time()}, {"s0", engine.steps()}};
  }
  settle_phase(engine, c.deposition, "heap", c.common.output.progress_seconds, record, log, state);
  log.write(engine, kFinalStage);
  return summarise(engine, log);
}

namespace {
// The repose cylinder's radius relative to the paper's 800 um (smoke has its own size).
double repose_scale(const std::string& scale) { return scale == "paper" ? 1.0 : 0.5; }


}  // namespace

PlannedSteps planned_steps(const ReposeCase& c, const World& initial, double dt) {
  PlannedSteps plan;
  const double particles = double(initial.particles.size());
  plan.add("fill", c.deposition.max_time, dt, particles);
  // the lift clears the column's top by d_max; the column is no taller than its insertion
  plan.add("lift", (c.insertion_height + c.powder.d_max) / c.lift_speed, dt, particles);
  plan.add("heap", c.deposition.max_time, dt, particles);
  return plan;
}

ReposeCase ReposeCase::read(ObjectReader& root) {
  ReposeCase c;
  c.common = read_common(root, kType);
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
    throw InputError(r.path_of("radius"), "must be at least twice the largest diameter");
  // expected solid volume from the tables' mean particle volume
  double solid = 0.0;
  {
    PsdSampler sampler(c.powder.coarse);
    std::mt19937_64 rng(12345);
    for (int i = 0; i < 4000; ++i) solid += model::sphere_volume_of_diameter(sampler.draw(rng));
    solid *= double(c.particle_count) / 4000.0 / (1.0 - c.powder.fine_fraction);
  }
  const double area = std::numbers::pi * c.cylinder_radius * c.cylinder_radius;
  c.insertion_height = 1.2 * solid / (c.deposition.insertion_fraction * area);  // margin for sampling noise
  c.cylinder_height = r.number("height", Dimension::Length, c.insertion_height + 2.0 * c.powder.d_max, positive());
  if (c.cylinder_height <= c.insertion_height)
    throw InputError(r.path_of("height"), "must exceed the insertion height " + std::to_string(c.insertion_height) + " m");
  r.finish();
  {
    SubObject a(root, "angle");
    ObjectReader& q = a.reader;
    c.bin_width = q.number("bin_width", Dimension::Length, c.powder.d50, positive());
    c.fit_low = q.number("fit_low", Dimension::Dimensionless, 0.1, {0.0, 1.0});
    c.fit_high = q.number("fit_high", Dimension::Dimensionless, 0.9, {0.0, 1.0});
    if (c.fit_high <= c.fit_low) throw InputError(q.path_of("fit_high"), "must exceed angle.fit_low");
    q.finish();
  }
  c.domain_half_width = 6.0 * c.cylinder_radius;
  return c;
}


}  // namespace ff::cases
