#include "core/cases/spreading.hpp"

#include <algorithm>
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
  w.adhesion = false;  // docs/model.md: no vdW between particles and the blade or the container
  return w;
}
}  // namespace

World initial_world(const SpreadingCase& c) {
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
  const auto x = refused_at("$.deposition.insertion_fraction", [&] {
    return insert_without_overlap(radii, Vec3(0.0, 0.0, 0.0), Vec3(L, W, c.insertion_height), box, rng);
  });
  add_particles(world, mix.diameters, mix.species, x);

  const int m = c.powder.wall_material;
  Wall bed;
  bed.name = "bed";
  bed.type = WallType::Plane;
  bed.point = Vec3::Zero();
  bed.normal = Vec3::UnitZ();
  bed.material = m;
  bed.adhesion = true;  // docs/model.md: the bed is a wall of infinite radius with vdW
  world.walls.push_back(bed);
  // the boxes span more than the periodic width, so no particle sees an edge along y
  world.walls.push_back(box_wall("blade", Vec3(-t, -0.5 * W, c.blade_gap), Vec3(0.0, 1.5 * W, c.blade_height), c.blade_material));
  world.walls.back().edge_radius = c.blade_edge_radius;
  // up into the blade's rounded edge, so the pile settles against one flat face
  world.walls.push_back(box_wall("gap_closure", Vec3(-t, -0.5 * W, -margin),
                                 Vec3(0.0, 1.5 * W, c.blade_gap + c.blade_edge_radius), c.blade_material));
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

void start_blade(World& world, const SpreadingCase& c) {
  world.walls[wall_index(world, "front_wall")].active = false;
  world.walls[wall_index(world, "gap_closure")].active = false;
  Wall& blade = world.walls[wall_index(world, "blade")];
  blade.motion.velocity = Vec3(c.blade_speed, 0.0, 0.0);
  blade.motion.start = world.time;
  blade.motion.end = world.time + c.max_travel / c.blade_speed;
}

RunSummary run(const SpreadingCase& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control) {
  const auto start = Clock::now();
  Engine engine = start_engine(control.resume ? World{} : initial_world(c), c.common, control);
  const std::size_t n = engine.world().particles.size();
  StageLog log(folder, record, control, start);
  json state = control.resume ? control.resume->runner
                              : json{{"phase", "deposition"}, {"t0", engine.time()}, {"s0", engine.steps()}};
  if (!control.resume) {
    record_engine(record, engine);
    std::int64_t fines = 0;
    for (int sp : engine.world().particles.species) fines += sp == 1;
    record.data()["fine_particles"] = fines;
    record.write();
    std::fprintf(stderr, "spreading: %zu particles (%lld fine), dt = %.3g s\n", n, static_cast<long long>(fines),
                 engine.dt());
    log.write(engine, SpreadingStages::inserted);
  }

  if (state["phase"] == "deposition") {
    settle_phase(engine, c.deposition, "pile", c.common.output.progress_seconds, record, log, state);
    log.write(engine, SpreadingStages::deposited);
    if (c.stop_after_deposition) {
      record.data()["end_reason"] = "stop after deposition";
      return summarise(engine, log);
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
        log.write(engine, SpreadingStages::blade(next_stage++));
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
  log.write(engine, kFinalStage);
  std::fprintf(stderr, "spreading: ended (%s) at blade travel %.4g m\n", end_reason.c_str(), travel);
  return summarise(engine, log);
}

namespace {
// A smaller scale shrinks the domain, never the experiment (docs/case_files.md, "Scales and costs"): the
// pile keeps the paper's height over the gap, and the gap, blade speed and bed thickness stay the
// paper's. `quick` halves the pile's length along x and its periodic width at the paper's height
// (a half-length, half-width slice of the paper's pile: at a quarter width, 2.3 largest diameters,
// a jam under the blade spanned the whole width in 1 of 4 seeds). `smoke` shrinks every side
// (a pile ~1.6 gaps tall: an unfaithful layer, for tests only).
constexpr double kPaperPileSide = 1400e-6;  // L = W of the paper's pile
struct SpreadingScale {
  double pile_length, width;
  bool paper_height;  // pile volume set so that the pile stands as tall as the paper's
  bool paper_trailing_margin;  // sampling ends the paper's 1400 um behind the blade, not pile_length
};
SpreadingScale spreading_scale(const std::string& scale) {
  if (scale == "paper") return {kPaperPileSide, kPaperPileSide, true, true};
  if (scale == "quick") return {0.5 * kPaperPileSide, 0.5 * kPaperPileSide, true, true};
  return {0.25 * kPaperPileSide, 0.25 * kPaperPileSide, false, false};
}
}  // namespace

PlannedSteps planned_steps(const SpreadingCase& c, const World& initial, double dt) {
  PlannedSteps plan;
  const double particles = double(initial.particles.size());
  plan.add("deposition", c.deposition.max_time, dt, particles);
  if (!c.stop_after_deposition) plan.add("spreading", c.max_travel / c.blade_speed, dt, particles);
  return plan;
}

std::optional<std::vector<std::string>> measured_stages(const SpreadingCase& c) {
  std::vector<std::string> out{SpreadingStages::deposited};
  if (!c.stop_after_deposition) {
    for (int k = 1; k <= c.stages; ++k) out.push_back(SpreadingStages::blade(k));
    out.push_back(kFinalStage);
  }
  return out;
}

SpreadingCase SpreadingCase::read(ObjectReader& root) {
  SpreadingCase s;
  s.common = read_common(root, kType);
  s.scale = read_scale(root);
  s.powder = read_powder(root, "baseline", true);
  s.deposition = read_deposition(root, 1e-15);
  const SpreadingScale scale = spreading_scale(s.scale);
  {
    SubObject o(root, "geometry");
    ObjectReader& r = o.reader;
    s.pile_length = r.number("pile_length", Dimension::Length, scale.pile_length, positive());
    s.width = r.number("width", Dimension::Length, scale.width, positive());
    // The paper's pile: solid volume 0.40 L^3 over an L x L footprint. At the paper's height the
    // volume over a pile_length x width footprint is 0.40 L^2 (pile_length x width) / pile_length^3
    // in units of pile_length^3 (0.40 for the paper's pile, 0.80 for quick's half length and width).
    const double paper_height_factor =
        0.40 * (kPaperPileSide / s.pile_length) * (s.width / s.pile_length);
    // At most 1.5 x the paper's pile height for this footprint (0.6 for the paper's L = W = 1400
    // um), so a wider or shorter pile keeps its paper-height default.
    const double most_factor = std::max(0.6, 1.5 * paper_height_factor);
    s.pile_volume_factor = r.number("pile_volume_factor", Dimension::Dimensionless,
                                    scale.paper_height ? paper_height_factor : 0.40, {0.0, most_factor, true, false});
    if (s.width < 2.0 * s.powder.d_max)
      throw InputError(r.path_of("width"), "must be at least twice the largest diameter (" + std::to_string(s.powder.d_max) + " m)");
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
    // The blade's own material, to vary its contact apart from the bed's. Read only when given,
    // so the canonical form (and the id) of a case without it stays what it was.
    s.blade_material = s.powder.wall_material;
    if (r.has("material")) {
      const std::string name = r.text("material");
      find_material(s.powder.materials, name, r.path_of("material"));
      s.blade_material = int(std::distance(s.powder.materials.begin(), s.powder.materials.find(name)));
    }
    // A rounded bottom edge (up to a half-round for the thickness' half), to measure what the
    // blade's shape does; read only when given, like the material.
    if (r.has("edge_radius"))
      s.blade_edge_radius = r.number("edge_radius", Dimension::Length, {}, {0.0, 0.5 * s.blade_thickness, false, false});
    // tall enough never to be overtopped: above the insertion region
    s.blade_height = r.number("height", Dimension::Length, s.insertion_height + 2.0 * s.powder.d_max, positive());
    if (s.blade_height <= s.insertion_height)
      throw InputError(r.path_of("height"), "must exceed the insertion height " + std::to_string(s.insertion_height) + " m, or the pile overtops the blade");
    r.finish();
  }
  // travel that lays the whole pile as a layer of mean solid fraction 0.25 over the gap height
  // (not 0.5: a pile lays a far sparser layer, so the stages would end long before it is laid)
  const double expected_travel = pile_volume / (0.25 * s.blade_gap * s.width);
  {
    SubObject o(root, "spreading");
    ObjectReader& r = o.reader;
    s.stages = int(r.integer("stages", 6, {1.0, 99.0}));
    s.stage_spacing = r.number("stage_spacing", Dimension::Length, expected_travel / (s.stages + 1), positive());
    s.max_travel = r.number("max_travel", Dimension::Length, 2.0 * expected_travel + s.pile_length, positive());
    if (s.max_travel < s.stages * s.stage_spacing)
      throw InputError(r.path_of("max_travel"), "must reach the last stage (stages x stage_spacing = " +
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
    s.sampling_trailing_margin = r.number("trailing_margin", Dimension::Length,
                                          scale.paper_trailing_margin ? kPaperPileSide : s.pile_length, non_negative());
    s.sampling_height = r.number("height", Dimension::Length, 2.0 * s.powder.d50, positive());
    r.finish();
  }
  return s;
}

}  // namespace ff::cases
