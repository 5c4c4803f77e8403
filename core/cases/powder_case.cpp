#include "core/cases/powder_case.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace ff::cases {

namespace {
Psd read_psd(ObjectReader& parent, const std::string& key, const std::string& fallback) {
  json& canon = parent.canonical_slot(key);
  const std::string path = parent.path_of(key);
  Psd psd;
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
        throw InputError(bp, "must be [d_min, d_max, mass_fraction] numbers in SI units");
      const double a = b[0], c = b[1], w = b[2];
      if (!(a > 0.0 && c >= a && w >= 0.0)) throw InputError(bp, "need 0 < d_min <= d_max and mass_fraction >= 0");
      if (w > 0.0) psd.bins.push_back({a, c, w});
      total += w;
    }
    if (psd.bins.empty()) throw InputError(path + ".bins", "must hold at least one bin with mass");
    if (std::abs(total - 1.0) > 5e-3) throw InputError(path + ".bins", "mass fractions sum to " + std::to_string(total) + ", allowed 1 within 0.005");
    for (auto& b : psd.bins) b.mass_fraction /= total;
    r.finish();
  } else {
    const std::string name = parent.text(key, fallback);
    const bool is_path = name.find('/') != std::string::npos || name.ends_with(".csv");
    const std::string file = is_path ? name : data_dir() + "/psd/" + name + ".csv";
    try {
      psd = load_psd(file);
    } catch (const std::exception& e) {
      throw InputError(path, std::string(e.what()) + " (give a shipped table: baseline, fines, pda, pda45, pdb, pdc; a .csv path; or {name, bins})");
    }
    psd.name = is_path ? file : name;
  }
  canon = json::object();
  canon["name"] = psd.name;
  canon["bins"] = json::array();
  for (const auto& b : psd.bins) canon["bins"].push_back({b.d_min, b.d_max, b.mass_fraction});
  return psd;
}

}  // namespace

PowderSpec read_powder(ObjectReader& root, const std::string& default_coarse, bool fines_allowed,
                       const Vec3& default_gravity) {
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
    throw InputError(root.path_of("fine_fraction"), "must be 0 for this case type");
  for (const auto& [name, material] : {std::pair{"coarse", coarse_material}, std::pair{"fine", fine_material}}) {
    model::Material m = find_material(materials, material, root.path_of("powders"));
    m.name = name;
    p.species.push_back(m);
  }
  p.materials = materials;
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
  if (d.max_time <= d.min_time) throw InputError(r.path_of("max_time"), "must exceed deposition.min_time");
  r.finish();
  return d;
}

std::string read_scale(ObjectReader& root) {
  return root.text("scale", "quick", {"smoke", "quick", "paper"});
}


std::vector<model::Material> PowderSpec::wall_materials() const {
  std::vector<model::Material> out;
  for (const auto& [name, m] : materials) out.push_back(m);
  return out;
}

const model::Material& PowderSpec::walls_material() const {
  return std::next(materials.begin(), wall_material)->second;
}

World powder_world(const PowderSpec& powder, const PeriodicBox& box) {
  World world;
  world.species = powder.species;
  world.wall_materials = powder.wall_materials();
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

Engine start_engine(World initial, const CommonSpec& common, const RunControl& control) {
  if (!control.resume) return make_engine(std::move(initial), common);
  const model::TimestepBound bound = ff::timestep_bound(control.resume->world, common.laws);
  return Engine(control.resume->world, common.laws, engine_options(common, bound), control.resume->engine);
}

StageLog::StageLog(io::RunFolder& folder, io::RunRecord& record, const RunControl& control, Clock::time_point start)
    : folder_(folder), record_(record), checkpointer_(control.checkpointer), start_(start) {
  if (control.resume) {
    stages_ = control.resume->stages;
    first_step_ = control.resume->engine.steps;
  }
}

io::RunSegment StageLog::segment(const Engine& engine) const {
  io::RunSegment s;
  s.first_step = first_step_;
  s.steps = engine.steps() - first_step_;
  s.particle_steps = double(s.steps) * double(engine.world().particles.size());
  s.compute_seconds = std::chrono::duration<double>(Clock::now() - start_).count();
  s.checkpoints_written = checkpointer_ ? checkpointer_->written() : 0;
  return s;
}

void StageLog::after_step(const Engine& engine, const std::function<json()>& state) {
  if (checkpointer_ && checkpointer_->due(engine.rebuilt_last_step(), engine.steps())) {
    // the record a resume starts from: this segment counted up to here, this checkpoint included
    io::RunSegment so_far = segment(engine);
    ++so_far.checkpoints_written;
    checkpointer_->write(engine.world(), engine.checkpoint(), state(), stages_, record_.with_segment(so_far));
  }
}

void StageLog::write(const Engine& engine, const std::string& stage) {
  if (folder_.contacts() && !engine.forces_current()) {
    // a stage at the very step a run resumed from: the pairs' loads are not in the checkpoint
    std::fprintf(stderr, "fineflow run: stage %s written without its contacts (no force evaluation since the resume)\n",
                 stage.c_str());
    folder_.write_stage(engine.world(), engine.steps(), stage);
  } else if (folder_.contacts()) {
    const std::vector<PairContact> contacts = engine.touching_contacts();
    folder_.write_stage(engine.world(), engine.steps(), stage, &contacts);
  } else {
    folder_.write_stage(engine.world(), engine.steps(), stage);
  }
  folder_.append_series(engine.time(), engine.steps(), engine.energy());
  stages_.push_back(stage);
  record_.data()["stages"] = stages_;
  record_.data()["threads"] = engine.threads_wanted();
  record_.write();
}

SettleResult settle_phase(Engine& engine, const DepositionSpec& spec, const std::string& phase,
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

RunSummary summarise(const Engine& engine, const StageLog& log) {
  RunSummary s;
  s.steps = engine.steps();
  s.simulated_time = engine.time();
  s.segment = log.segment(engine);
  s.stages = log.stages();
  return s;
}

}  // namespace ff::cases
