#include "core/cases/adhesion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <random>

#include "core/cases/packing.hpp"
#include "core/cases/powder_case.hpp"
#include "core/model/adhesion.hpp"
#include "core/model/calibration.hpp"
#include "core/model/sphere.hpp"

namespace ff::cases {

using io::json;

namespace {
Wall bed_wall(int material) {
  Wall bed;
  bed.name = "bed";
  bed.type = WallType::Plane;
  bed.normal = Vec3::UnitZ();
  bed.material = material;
  bed.adhesion = true;
  return bed;
}

json round_json(const EscapeRound& r) {
  json j = json::array();
  for (std::size_t i = 0; i < r.radii.size(); ++i)
    j.push_back({{"radius", r.radii[i]},
                 {"outcome", r.outcome[i] > 0 ? "escaped" : r.outcome[i] < 0 ? "adhered" : "undecided"}});
  return j;
}
}  // namespace

World escape_world(const AdhesionCase& c, const std::vector<double>& radii) {
  const double r_max = *std::max_element(radii.begin(), radii.end());
  const double spacing = 4.0 * r_max;  // beyond the pair interaction range (2 r + r/4)
  PeriodicBox box;
  box.lo = Vec3(-spacing, -spacing, 0.0);
  box.hi = Vec3(spacing * double(radii.size()), spacing, 2.0 * spacing);
  World world = powder_world(c.powder, box);
  const model::Material& m = world.species[0];
  for (std::size_t i = 0; i < radii.size(); ++i) {
    const double r = radii[i];
    const double mass = model::sphere_volume(r) * m.density;
    const double v0 = std::sqrt(2.0 * model::gravity_work_over_range(r, m.density, c.reference_gravity) / mass);
    world.particles.add(std::int64_t(i), 0, r, m.density, Vec3(spacing * double(i), 0.0, r), Vec3(0.0, 0.0, v0),
                        Vec3::Zero());
  }
  world.walls.push_back(bed_wall(c.powder.wall_material));
  return world;
}

EscapeRound run_escape_round(Engine& engine, const AdhesionCase& c, const std::vector<double>& radii) {
  EscapeRound round{radii, std::vector<int>(radii.size(), 0)};
  const std::int64_t limit = std::int64_t(std::ceil(c.escape_time / engine.dt()));
  std::size_t decided = 0;
  for (std::int64_t s = 0; s < limit && decided < radii.size(); ++s) {
    engine.step();
    const Particles& p = engine.world().particles;
    for (std::size_t k = 0; k < p.size(); ++k) {
      const std::size_t id = std::size_t(p.id[k]);
      if (round.outcome[id] != 0) continue;
      const double gap = p.x[k].z() - p.radius[k];
      // escaped: beyond the range (nothing acts there) and moving away; adhered: turned back
      if (gap > model::vdw_range(p.radius[k]) && p.v[k].z() > 0.0) round.outcome[id] = 1, ++decided;
      else if (p.v[k].z() < 0.0) round.outcome[id] = -1, ++decided;
    }
  }
  return round;
}

namespace {

// Rounds last milliseconds of simulated time: no checkpoints; a resume runs it again.
RunSummary run_escape(const AdhesionCase& c, io::RunFolder& folder, io::RunRecord& record,
                      const RunControl& control) {
  const auto start = Clock::now();
  RunControl fresh;
  (void)control;
  StageLog log(folder, record, fresh, start);
  std::vector<double> radii = c.escape_radii;
  std::sort(radii.begin(), radii.end());
  json rounds = json::array();
  std::int64_t steps = 0;
  double particle_steps = 0.0;
  std::optional<Engine> engine;
  double lo = 0.0, hi = 0.0;  // bracket: largest adhered, smallest escaped
  for (int k = 0; k <= c.refine_rounds; ++k) {
    engine.emplace(make_engine(escape_world(c, radii), c.common));
    const EscapeRound round = run_escape_round(*engine, c, radii);
    steps += engine->steps();
    particle_steps += double(engine->steps()) * double(radii.size());
    rounds.push_back(round_json(round));
    log.write(*engine, AdhesionStages::round(k));
    for (std::size_t i = 0; i < radii.size(); ++i) {
      if (round.outcome[i] < 0) lo = std::max(lo, radii[i]);
      if (round.outcome[i] > 0) hi = hi == 0.0 ? radii[i] : std::min(hi, radii[i]);
    }
    record.data()["escape"] = {{"rounds", rounds}, {"bracket", {lo, hi}}};
    record.write();
    if (!(lo > 0.0 && hi > lo)) {
      std::fprintf(stderr, "escape test: no bracket after round %d (all radii %s); refinement stops\n", k,
                   lo > 0.0 ? "adhered" : "escaped");
      break;
    }
    if (k == c.refine_rounds) break;
    radii.clear();
    for (int i = 1; i <= c.radii_per_round; ++i) radii.push_back(lo + (hi - lo) * i / (c.radii_per_round + 1));
  }
  const model::Material& m = c.powder.species[0];
  record.data()["escape"]["critical_radius_eq12"] =
      model::critical_radius_from_cutoff(m.z0, m.hamaker, m.density, c.reference_gravity);
  log.write(*engine, kFinalStage);
  RunSummary s;
  s.steps = steps;
  s.simulated_time = engine->time();
  s.segment.steps = steps;  // every round's, each with its own particles
  s.segment.particle_steps = particle_steps;
  s.segment.compute_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  s.stages = log.stages();
  return s;
}

}  // namespace

World tapoff_world(const AdhesionCase& c) {
  std::mt19937_64 rng(std::uint64_t(c.common.seed));
  const PsdSampler sampler(c.powder.coarse);
  std::vector<double> diameters;
  double area = 0.0;
  for (std::int64_t i = 0; i < c.particle_count; ++i) {
    diameters.push_back(sampler.draw(rng));
    area += std::numbers::pi / 4.0 * diameters.back() * diameters.back();
  }
  const double side = std::max(std::sqrt(area / c.coverage), 2.5 * c.powder.d_max);
  PeriodicBox box;
  box.lo = Vec3(0.0, 0.0, -c.tap_speed * c.tap_time - c.powder.d_max);
  box.hi = Vec3(side, side, 4.0 * c.powder.d_max);
  box.periodic = {true, true, false};
  World world = powder_world(c.powder, box);
  std::vector<double> radii(diameters.size());
  for (std::size_t i = 0; i < radii.size(); ++i) radii[i] = 0.5 * diameters[i];
  // one layer at zero gap on the plate: overlap-free in the plane
  const Placement on_plate = [](Vec3& x, double r) { x.z() = r; return true; };
  const auto x = refused_at("$.tapoff.coverage", [&] {
    return insert_without_overlap(radii, Vec3(0.0, 0.0, 0.0), Vec3(side, side, c.powder.d_max), box, rng, 20000,
                                  on_plate);
  });
  add_particles(world, diameters, std::vector<int>(diameters.size(), 0), x);
  world.walls.push_back(bed_wall(c.powder.wall_material));
  return world;
}

namespace {

RunSummary run_tapoff(const AdhesionCase& c, io::RunFolder& folder, io::RunRecord& record,
                      const RunControl& control) {
  const auto start = Clock::now();
  Engine engine = start_engine(control.resume ? World{} : tapoff_world(c), c.common, control);
  const std::size_t n = engine.world().particles.size();
  StageLog log(folder, record, control, start);
  json state = control.resume ? control.resume->runner
                              : json{{"phase", "layer"}, {"t0", engine.time()}, {"s0", engine.steps()}};
  if (!control.resume) {
    record_engine(record, engine);
    record.write();
  }
  if (state["phase"] == "layer") {
    settle_phase(engine, c.deposition, "layer", c.common.output.progress_seconds, record, log, state);
    log.write(engine, AdhesionStages::settled);
    // the tap tests the energy statement (docs/study.md Case 3): gravity off, the plate leaves at V_tap
    World& world = engine.world();
    world.gravity = Vec3::Zero();
    Wall& plate = world.walls[wall_index(world, "bed")];
    plate.motion.velocity = Vec3(0.0, 0.0, -c.tap_speed);
    plate.motion.start = engine.time();
    plate.motion.end = engine.time() + c.tap_time;
    engine.walls_changed();
    state = {{"phase", "tap"}, {"t0", engine.time()}, {"s0", engine.steps()}};
  }
  const std::int64_t s0 = state["s0"].get<std::int64_t>();
  const std::int64_t steps = std::int64_t(std::ceil(c.tap_time / engine.dt()));
  io::Progress progress("tap", steps, n, c.common.output.progress_seconds);
  while (engine.steps() - s0 < steps) {
    engine.step();
    log.after_step(engine, [&] { return state; });
    progress.update(engine.steps() - s0, engine.time());
  }
  progress.finish(steps, engine.time());
  log.write(engine, kFinalStage);
  return summarise(engine, log);
}

}  // namespace

RunSummary run(const AdhesionCase& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control) {
  return c.escape() ? run_escape(c, folder, record, control) : run_tapoff(c, folder, record, control);
}

World initial_world(const AdhesionCase& c) { return c.escape() ? escape_world(c, c.escape_radii) : tapoff_world(c); }

PlannedSteps planned_steps(const AdhesionCase& c, const World& initial, double dt) {
  PlannedSteps plan;
  const double particles = double(initial.particles.size());
  if (c.escape()) {
    // round 0 launches the listed radii, each refinement round radii_per_round new ones (each
    // round's dt is taken as round 0's: the refined radii lie inside round 0's bracket)
    for (int k = 0; k <= c.refine_rounds; ++k)
      plan.add(AdhesionStages::round(k), c.escape_time, dt, k == 0 ? particles : double(c.radii_per_round));
  } else {
    plan.add("layer", c.deposition.max_time, dt, particles);
    plan.add("tap", c.tap_time, dt, particles);
  }
  return plan;
}

std::optional<std::vector<std::string>> measured_stages(const AdhesionCase& c) {
  std::vector<std::string> out;
  if (c.escape())
    for (int k = 0; k <= c.refine_rounds; ++k) out.push_back(AdhesionStages::round(k));
  out.push_back(kFinalStage);
  return out;
}

AdhesionCase AdhesionCase::read(ObjectReader& root) {
  AdhesionCase c;
  c.common = read_common(root, kType);
  c.scale = read_scale(root);
  c.mode = root.text("mode", "escape", {"escape", "tapoff"});
  // the escape test runs without gravity (docs/study.md Case 3, (a)); W_g uses escape.reference_gravity
  c.powder = read_powder(root, c.escape() ? "fines" : "pda", false, c.escape() ? Vec3::Zero() : Vec3(0.0, 0.0, -9.81));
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
      if (c.escape_radii.size() < 2) throw InputError(r.path_of("radii"), "must list at least 2 radii");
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

}  // namespace ff::cases
