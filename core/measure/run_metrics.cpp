// `fineflow metrics RUN_DIR`: every metric of a run from its snapshots alone, each case type
// measured by its own function below from the stages its type lists (core/cases).
#include "core/measure/run_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <vector>

#include "core/cases/cases.hpp"
#include "core/io/provenance.hpp"
#include "core/io/file_write.hpp"
#include "core/io/snapshot.hpp"
#include "core/metrics/adhesion.hpp"
#include "core/metrics/blade_flow.hpp"
#include "core/metrics/coordination.hpp"
#include "core/metrics/flowability.hpp"
#include "core/metrics/lognormal.hpp"
#include "core/metrics/particle_set.hpp"
#include "core/metrics/pile.hpp"
#include "core/metrics/projection_index.hpp"
#include "core/metrics/repose.hpp"
#include "core/metrics/surface.hpp"
#include "core/metrics/volume.hpp"
#include "core/model/calibration.hpp"

namespace ff::measure {

using namespace metrics;  // the metrics themselves, as pure functions

namespace fs = std::filesystem;
using io::json;

namespace {

constexpr double kRad = 180.0 / 3.14159265358979323846;
constexpr double kReqBinWidth = 1e-6;  // 1 um bins: comparable across runs

// The metrics and series lists; (name, stage) is unique, an undefined value is null + note.
class Document {
 public:
  void metric(const std::string& name, const std::string& stage, double value, const std::string& unit,
              const std::string& note_if_undefined = "") {
    claim(name, stage);
    json m = {{"name", name}, {"stage", stage}, {"unit", unit}};
    if (std::isfinite(value)) {
      m["value"] = value;
    } else {
      m["value"] = nullptr;
      m["note"] = note_if_undefined.empty() ? "undefined for this state" : note_if_undefined;
    }
    metrics_.push_back(m);
  }
  void undefined(const std::string& name, const std::string& stage, const std::string& unit, const std::string& note) {
    metric(name, stage, std::nan(""), unit, note);
  }
  void series(const std::string& name, const std::string& stage, const std::string& x_unit, const std::string& unit,
              const std::vector<double>& x, const std::vector<double>& value) {
    claim("series:" + name, stage);
    json v = json::array();
    for (double y : value) v.push_back(std::isfinite(y) ? json(y) : json(nullptr));
    series_.push_back({{"name", name}, {"stage", stage}, {"x_unit", x_unit}, {"unit", unit}, {"x", x}, {"value", v}});
  }
  json metrics_ = json::array(), series_ = json::array();

 private:
  void claim(const std::string& name, const std::string& stage) {
    if (!seen_.insert(name + "\n" + stage).second)
      throw std::logic_error("metric " + name + " at stage " + stage + " written twice");
  }
  std::set<std::string> seen_;
};

// One handler per case type for std::visit.
template <class... F> struct Overloaded : F... {
  using F::operator()...;
};

struct Stage {
  std::string name;
  io::Snapshot snapshot;
  Particles particles;
  PeriodicBox box;
  std::vector<Wall> walls;
};

Stage load_stage(const fs::path& file, const std::string& name) {
  Stage s;
  s.name = name;
  s.snapshot = io::read_snapshot(file.string());
  s.particles = particles_from_snapshot(s.snapshot);
  s.box = io::snapshot_box(s.snapshot.header, file.string());
  s.walls = io::snapshot_walls(s.snapshot.header, file.string());
  return s;
}

const Wall& required_wall(const Stage& s, const std::string& name, const fs::path& file) {
  const Wall* w = find_wall(s.walls, name);
  if (!w) throw io::InputError(file.string() + " header.walls", "has no wall named \"" + name + "\"");
  return *w;
}

// The bed must be the plane z = const facing +z for the elevation-based metrics.
double bed_height(const Wall& bed, const fs::path& file) {
  if (bed.type != WallType::Plane || std::abs(bed.normal.z() - 1.0) > 1e-9)
    throw io::InputError(file.string() + " header.walls[bed]", "must be a plane with normal [0, 0, 1]");
  return bed.point.z();
}

// gamma_f, gamma_e, the Req fit and histogram of the pile (Eq. 17, 21, 23, 24).
void flowability_metrics(Document& doc, const Stage& s, const std::vector<ClosePair>& pairs,
                         const std::vector<char>& in_pile, const std::vector<model::Material>& species,
                         const Wall* bed, bool bed_adhesion, const model::Material& bed_material, double gravity) {
  const auto interactions = pile_interactions(s.particles, pairs, in_pile, species, bed_adhesion ? bed : nullptr, bed_material);
  const Vec3 bed_point = bed ? bed->point : Vec3::Zero();
  const Vec3 bed_normal = bed ? bed->normal : Vec3::UnitZ();
  const Flowability f = flowability(s.particles, in_pile, interactions, gravity, bed_point, bed_normal);
  const std::string& st = s.name;
  doc.metric("pile_particles", st, f.particles, "1");
  doc.metric("vdw_interactions", st, f.interactions, "1");
  doc.metric("vdw_bed_interactions", st, f.bed_interactions, "1");
  doc.metric("gamma_f", st, f.gamma_f, "1", f.particles ? "zero gravity: no weight" : "no particles in the pile");
  if (bed)
    doc.metric("gamma_e", st, f.gamma_e, "1", f.particles ? "no gravitational potential energy above the bed" : "no particles in the pile");
  else
    doc.undefined("gamma_e", st, "1", "no plane wall to measure elevations from");
  std::vector<double> req, req_pairs;
  for (const auto& k : interactions) {
    req.push_back(k.req);
    if (!k.with_bed) req_pairs.push_back(k.req);
  }
  doc.metric("req_count", st, double(req.size()), "1");
  if (req.size() >= 2) {
    const LognormalFit fit = fit_lognormal(req);
    doc.metric("req_log_mu", st, fit.mu, "1");
    doc.metric("req_log_sigma", st, fit.sigma, "1");
    doc.metric("req_mean", st, fit.mean, "m");
  } else {
    for (const char* name : {"req_log_mu", "req_log_sigma"}) doc.undefined(name, st, "1", "fewer than 2 interactions");
    doc.undefined("req_mean", st, "m", "fewer than 2 interactions");
  }
  // Rbar_eq of the particle pairs alone (Eq. 22's Req = Ra Rb / (Ra + Rb)): the value compared
  // with the paper; the bed's interactions (Req = R) raise the mean above
  doc.metric("req_pairs_count", st, double(req_pairs.size()), "1");
  doc.metric("req_pairs_mean", st, req_pairs.size() >= 2 ? fit_lognormal(req_pairs).mean : std::nan(""), "m",
             "fewer than 2 particle pairs");
  const Histogram h = histogram(req, kReqBinWidth);
  doc.series("req_histogram", st, "m", "1", h.centre, h.fraction);
}

constexpr const char* kPiMetrics[] = {"pi", "pi_uncorrected", "pi_uncorrected_uniform", "pi_uncorrected_uniform_sd"};

// psi, alpha, xi, coverage, PI in the sampling region (Eq. 14-16, 18-20).
void bed_metrics(Document& doc, const Stage& s, const std::vector<ClosePair>& pairs, const Region& region,
                 double d50) {
  const std::string& st = s.name;
  const Particles& p = s.particles;
  const VolumeFraction v = volume_fraction(p, s.box, pairs, region);
  doc.metric("psi", st, v.psi, "1");
  const double hb = region.hi.z() - region.lo.z();
  // alpha twice: over the interactions within the contact model's range (the paper's PFC
  // contacts, compared with the paper) and over overlapping contacts only
  const char* no_alpha = "the sampling region is narrower than one measurement sphere";
  const Coordination c = coordination_number(p, s.box, interaction_counts(p, pairs, s.walls), region, 0.5 * hb,
                                             region.lo.z() + 0.5 * hb);
  const Coordination c_overlap = coordination_number(p, s.box, contact_counts(p, pairs, s.walls), region, 0.5 * hb,
                                                     region.lo.z() + 0.5 * hb);
  if (c.spheres && !c.spheres_used) no_alpha = "no particle in any measurement sphere";
  doc.metric("alpha_range", st, c.spheres_used ? c.alpha : std::nan(""), "1", no_alpha);
  doc.metric("alpha_overlap", st, c_overlap.spheres_used ? c_overlap.alpha : std::nan(""), "1", no_alpha);
  doc.metric("alpha_spheres_used", st, c.spheres_used, "1");
  const Roughness r = surface_roughness(p, s.box, region, region.lo.z(), d50);
  doc.metric("xi", st, r.xi, "1", "a single ray");
  doc.metric("coverage", st, r.coverage, "1");
  doc.metric("top_mean", st, r.mean_elevation, "m");
  std::vector<std::array<double, 2>> fines;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.species[i] == 1 && p.x[i].x() >= region.lo.x() && p.x[i].x() < region.hi.x()) {
      const Vec3 x = s.box.wrap(p.x[i]);
      fines.push_back({x.x(), x.y()});
    }
  doc.metric("pi_fines", st, double(fines.size()), "1");
  if (fines.size() >= 3) {
    const ProjectionIndex pi = projection_index(fines, {region.lo.x(), region.lo.y()}, {region.hi.x(), region.hi.y()});
    const UniformExpectation uniform =
        uniform_pi_uncorrected(int(fines.size()), {region.lo.x(), region.lo.y()}, {region.hi.x(), region.hi.y()});
    doc.metric("pi", st, pi.pi, "1");
    doc.metric("pi_uncorrected", st, pi.pi_uncorrected, "1");
    doc.metric("pi_uncorrected_uniform", st, uniform.mean, "1");
    doc.metric("pi_uncorrected_uniform_sd", st, uniform.sd, "1");
  } else {
    for (const char* name : kPiMetrics) doc.undefined(name, st, "1", "fewer than 3 fine particles in the sampling region");
  }
}

void bed_undefined(Document& doc, const std::string& st, const std::string& note) {
  for (const char* name : {"psi", "alpha_range", "alpha_overlap", "xi", "coverage"}) doc.undefined(name, st, "1", note);
  doc.undefined("top_mean", st, "m", note);
  for (const char* name : kPiMetrics) doc.undefined(name, st, "1", note);
}

// The stages the case type writes, in order; a scene's are the t<index> stages its run listed.
std::vector<std::string> expected_stages(const cases::CaseFile& c, const std::vector<std::string>& listed) {
  if (auto stages = cases::measured_stages(c)) return *stages;
  return listed;
}

// The stages run.json lists as written: only these are measured, whatever else the folder
// holds. A run that wrote none has no list.
std::vector<std::string> listed_stages(const json& record, const std::string& file) {
  std::vector<std::string> out;
  if (!record.contains("stages")) return out;
  const json& list = record["stages"];
  if (!list.is_array()) throw io::InputError(file + ": $.stages", "must be an array of stage names");
  for (std::size_t k = 0; k < list.size(); ++k) {
    if (!list[k].is_string())
      throw io::InputError(file + ": $.stages[" + std::to_string(k) + "]", "must be a stage name (a string)");
    out.push_back(list[k].get<std::string>());
  }
  return out;
}

// The flow at the blade while it moves (docs/metrics.md): where the pile ahead of it turns from
// the bed's rest to the blade's speed, and how much solid passes under it.
void blade_flow(Document& doc, const cases::SpreadingCase& c, const Stage& s, double bed_z, double back, double front) {
  const double slice = 0.25 * c.powder.d50, gap = c.blade_gap, speed = c.blade_speed;
  const int slices = int(std::ceil(2.0 * gap / slice));
  const double width = s.box.hi.y() - s.box.lo.y();
  const SliceProfile ahead = slice_profile(s.particles, front, front + 2.0 * c.powder.d50, width, bed_z, slice, slices);
  const SliceProfile under = slice_profile(s.particles, back, front, width, bed_z, slice, slices);
  const auto over_speed = [&](const SliceProfile& f) {
    std::vector<double> u;
    for (double vx : f.mean_vx) u.push_back(vx / speed);
    return u;
  };
  const std::vector<double> u_ahead = over_speed(ahead), u_under = over_speed(under);
  doc.series("flow_ahead_solid_fraction", s.name, "m", "1", ahead.height, ahead.solid_fraction);
  doc.series("flow_ahead_vx_over_v", s.name, "m", "1", ahead.height, u_ahead);
  doc.series("flow_under_solid_fraction", s.name, "m", "1", under.height, under.solid_fraction);
  doc.series("flow_under_vx_over_v", s.name, "m", "1", under.height, u_under);
  doc.metric("shear_band_height", s.name, first_crossing(ahead.height, u_ahead, 0.5), "m",
             "the solid ahead of the blade never reaches half the blade's speed");
  doc.metric("gap_solid_height", s.name, solid_height(under, slice, gap), "m");
  // in the blade's frame the solid under it moves back at V - vx: what it leaves per unit area
  SliceProfile left_behind = under;
  for (std::size_t k = 0; k < under.height.size(); ++k)
    if (under.solid_fraction[k] > 0.0) left_behind.solid_fraction[k] *= 1.0 - u_under[k];
  doc.metric("gap_passed_height", s.name, solid_height(left_behind, slice, gap), "m");
}

void spreading_stage(Document& doc, const cases::SpreadingCase& c, const Stage& s, const fs::path& file) {
  const Wall& bed = required_wall(s, "bed", file);
  const Wall& blade = required_wall(s, "blade", file);
  const double bed_z = bed_height(bed, file);
  const Particles& p = s.particles;
  const auto pairs = close_pairs(p, s.box);
  const double front = blade.center.x() + blade.half_extents.x();
  std::vector<char> ahead(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) ahead[i] = p.x[i].x() > front;
  const model::Material& wall_material = c.powder.walls_material();
  flowability_metrics(doc, s, pairs, ahead, c.powder.species, &bed, true, wall_material, c.powder.gravity.norm());
  const PileComposition pc = pile_composition(p, ahead, c.comoving_threshold * c.blade_speed);
  doc.metric("lambda", s.name, pc.lambda, "1", "no fine particles ahead of the blade");
  doc.metric("comoving_fraction", s.name, pc.comoving_fraction, "1", "no particles ahead of the blade");
  doc.metric("blade_front_x", s.name, front, "m");
  if (s.name == cases::SpreadingStages::deposited) return;
  const double back = blade.center.x() - blade.half_extents.x();
  if (cases::SpreadingStages::is_blade(s.name)) blade_flow(doc, c, s, bed_z, back, front);
  // the bed: x from the pile's initial front edge to the margin behind the blade's back face
  Region region;
  region.lo = Vec3(c.pile_length, s.box.lo.y(), bed_z);
  region.hi = Vec3(back - c.sampling_trailing_margin, s.box.hi.y(), bed_z + c.sampling_height);
  const double length = region.hi.x() - region.lo.x();
  const bool final_stage = s.name == cases::kFinalStage;
  if (length <= 0.0 && !final_stage) return;  // blade stages: only once the bed has begun
  doc.metric("sampling_length", s.name, length, "m");
  if (!s.box.periodic[1])
    throw io::InputError(file.string() + " header.box.periodic", "a spreading bed must be periodic in y");
  if (length <= 0.0)
    bed_undefined(doc, s.name, "empty sampling region: the blade's back face minus the trailing margin is not beyond the pile length");
  else
    bed_metrics(doc, s, pairs, region, c.powder.d50);
}

void repose_final(Document& doc, const cases::ReposeCase& c, const Stage& s, const fs::path& file) {
  const double bed_z = bed_height(required_wall(s, "bed", file), file);
  const Wall* cylinder = find_wall(s.walls, "cylinder");
  const Vec3 axis = cylinder ? cylinder->center : Vec3::Zero();
  if (s.particles.size() == 0) {
    for (const char* name : {"repose_angle_fit", "repose_angle_2h_d"}) doc.undefined(name, s.name, "deg", "no particles");
    return;
  }
  const ReposeAngle a = repose_angle(s.particles, axis, bed_z, c.bin_width, c.fit_low, c.fit_high);
  doc.metric("repose_angle_fit", s.name, a.angle_fit * kRad, "deg", "fewer than 2 profile bins between the fit bounds");
  doc.metric("repose_angle_2h_d", s.name, a.angle_2h_d * kRad, "deg");
  doc.metric("heap_height", s.name, a.height, "m");
  doc.metric("heap_base_diameter", s.name, a.base_diameter, "m");
  doc.metric("repose_fit_bins", s.name, a.fit_bins, "1");
  doc.metric("repose_retained_fraction", s.name, retained_fraction(s.particles, axis, c.cylinder_radius), "1");
  doc.series("heap_profile", s.name, "m", "m", a.bin_centre, a.bin_top);
}

void escape_results(Document& doc, const cases::AdhesionCase& c, const std::vector<Stage>& stages,
                    const fs::path& snapshots) {
  std::vector<double> radii;
  std::vector<char> adhered;
  for (const Stage& s : stages) {
    const auto flags = adhered_to(s.particles, required_wall(s, "bed", snapshots / (s.name + ".csv")));
    std::vector<double> r(s.particles.radius), a(flags.begin(), flags.end());
    doc.series("escape_adhered", s.name, "m", "1", r, a);
    // `final` repeats the last round: a repeated result leaves the bracket unchanged
    radii.insert(radii.end(), r.begin(), r.end());
    adhered.insert(adhered.end(), flags.begin(), flags.end());
  }
  const EscapeBracket b = escape_bracket(radii, adhered);
  const std::string st = cases::kFinalStage;
  doc.metric("escape_largest_adhering_radius", st, b.largest_adhering, "m", "no particle adhered");
  doc.metric("escape_smallest_escaping_radius", st, b.smallest_escaping, "m", "no particle escaped");
  doc.metric("escape_bracket_consistent", st, b.consistent ? 1.0 : 0.0, "1");
  doc.metric("critical_radius", st, b.critical, "m", "the radii do not bracket the critical radius");
  const model::MixedMaterial m = model::mix(c.powder.species.at(0), c.powder.walls_material());
  double analytic = std::nan("");
  try {
    analytic = model::critical_radius_from_cutoff(m.z0, m.hamaker, c.powder.species.at(0).density, c.reference_gravity);
  } catch (const std::exception&) {
  }
  doc.metric("critical_radius_analytic", st, analytic, "m", "no radius adheres at this z0 (inverse of Eq. 12)");
  doc.metric("critical_radius_relative_error", st, (b.critical - analytic) / analytic, "1",
             "needs both the simulated and the analytic critical radius");
}

void tapoff_results(Document& doc, const cases::AdhesionCase& c, const Stage& s, const fs::path& file) {
  const auto flags = adhered_to(s.particles, required_wall(s, "bed", file));
  std::vector<double> edges;
  for (const auto& bin : c.powder.coarse.bins) {
    edges.push_back(bin.d_min);
    edges.push_back(bin.d_max);
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const TapOff t = tap_off(s.particles, flags, edges);
  doc.metric("adhered_particles", s.name, t.adhered, "1");
  doc.metric("adhered_fraction", s.name, t.fraction, "1", "no particles");
  doc.metric("largest_adhered_diameter", s.name, t.largest_adhered_diameter, "m", "no particle adhered");
  doc.series("adhered_count", s.name, "m", "1", t.bin_centre, t.adhered_count);
  std::vector<double> share(t.adhered_count.size());
  for (std::size_t k = 0; k < share.size(); ++k)
    share[k] = t.total_count[k] > 0.0 ? t.adhered_count[k] / t.total_count[k] : std::nan("");
  doc.series("adhered_fraction_by_size", s.name, "m", "1", t.bin_centre, share);
}

void scene_stage(Document& doc, const cases::SceneCase& c, const Stage& s, const fs::path& file) {
  const Particles& p = s.particles;
  const auto pairs = close_pairs(p, s.box);
  // the first active plane is the bed, with the material and vdW flag the case gives it
  const Wall* bed = nullptr;
  bool bed_adhesion = false;
  model::Material bed_material = c.world.wall_materials.empty() ? model::Material{} : c.world.wall_materials.front();
  for (std::size_t k = 0; k < s.walls.size() && !bed; ++k)
    if (s.walls[k].type == WallType::Plane && s.walls[k].active) {
      if (k >= c.world.walls.size() || c.world.walls[k].name != s.walls[k].name)
        throw io::InputError(file.string() + " header.walls[" + std::to_string(k) + "]", "does not match the case's walls");
      bed = &s.walls[k];
      bed_material = c.world.wall_materials.at(c.world.walls[k].material);
      bed_adhesion = c.world.walls[k].adhesion;  // without vdW it still defines the elevations
    }
  std::vector<char> all(p.size(), 1);
  flowability_metrics(doc, s, pairs, all, c.world.species, bed, bed_adhesion, bed_material, c.world.gravity.norm());
  doc.metric("mean_contact_count", s.name, p.size() ? mean_contact_count(contact_counts(p, pairs, s.walls)) : std::nan(""),
             "1", "no particles");
  // a settled bed's packing away from its floor and its surface: psi (Eq. 14) in the slab from
  // 0.2 to 0.7 of its height (the highest particle top above the bed), the domain's full width
  if (p.size() && bed) {
    double top = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < p.size(); ++k) top = std::max(top, p.x[k].z() + p.radius[k]);
    const double base = bed->point.z(), height = top - base;
    Region slab;
    slab.lo = Vec3(s.box.lo.x(), s.box.lo.y(), base + 0.2 * height);
    slab.hi = Vec3(s.box.hi.x(), s.box.hi.y(), base + 0.7 * height);
    if (height > 0.0) doc.metric("slab_solid_fraction", s.name, volume_fraction(p, s.box, pairs, slab).psi, "1");
    else doc.undefined("slab_solid_fraction", s.name, "1", "no particle above the bed");
  } else {
    doc.undefined("slab_solid_fraction", s.name, "1", p.size() ? "no plane wall as the bed" : "no particles");
  }
}

}  // namespace

cases::CaseFile folder_case(const std::string& run_dir) {
  return cases::parse_case(io::load_json_file((fs::path(run_dir) / "case.json").string()));
}

json run_metrics(const std::string& run_dir) {
  const fs::path dir(run_dir);
  if (!fs::is_directory(dir)) throw io::InputError(run_dir, "is not a run folder");
  const cases::CaseFile c = folder_case(run_dir);
  const json record = io::load_json_file((dir / "run.json").string());
  if (!record.contains("solver") || !record["solver"].is_string())
    throw io::InputError((dir / "run.json").string() + ": $.solver", "must be a string (\"core\" or \"yade\")");
  if (record.contains("case_id") && record["case_id"].is_string() && record["case_id"] != c.case_id)
    throw io::InputError((dir / "run.json").string() + ": $.case_id",
                        "is " + record["case_id"].get<std::string>() + " but case.json hashes to " + c.case_id);

  Document doc;
  const fs::path snapshots = dir / "snapshots";
  std::vector<Stage> stages;
  json missing = json::array(), measured = json::array();
  const std::vector<std::string> listed = listed_stages(record, (dir / "run.json").string());
  for (const std::string& name : expected_stages(c, listed)) {
    const fs::path file = snapshots / (name + ".csv");
    if (std::find(listed.begin(), listed.end(), name) == listed.end() || !fs::exists(file)) {
      missing.push_back(name);
      continue;
    }
    stages.push_back(load_stage(file, name));
    measured.push_back(name);
  }
  const auto file_of = [&](const Stage& s) { return snapshots / (s.name + ".csv"); };
  std::visit(Overloaded{
                 [&](const cases::SceneCase& t) {
                   for (const Stage& s : stages) scene_stage(doc, t, s, file_of(s));
                 },
                 [&](const cases::SpreadingCase& t) {
                   for (const Stage& s : stages) spreading_stage(doc, t, s, file_of(s));
                 },
                 [&](const cases::ReposeCase& t) {
                   for (const Stage& s : stages) repose_final(doc, t, s, file_of(s));
                 },
                 [&](const cases::AdhesionCase& t) {
                   if (!t.escape())
                     for (const Stage& s : stages) tapoff_results(doc, t, s, file_of(s));
                   else if (!stages.empty())
                     escape_results(doc, t, stages, snapshots);
                 },
             },
             c.spec);

  json out;
  out["format"] = "fineflow-metrics";
  out["version"] = 1;
  out["case_id"] = c.case_id;
  out["case_type"] = c.case_type;
  out["solver"] = record["solver"];
  out["code_version"] = io::code_version();
  out["run_status"] = record.value("status", "unknown");
  out["stages"] = measured;
  out["missing_stages"] = missing;
  out["metrics"] = doc.metrics_;
  out["series"] = doc.series_;
  return out;
}

json write_run_metrics(const std::string& run_dir, const std::string& out_file) {
  const json doc = run_metrics(run_dir);
  const std::string file = out_file.empty() ? (fs::path(run_dir) / "metrics.json").string() : out_file;
  io::write_atomically(file, doc.dump(2, ' ', false, json::error_handler_t::replace) + '\n', "metrics.json");
  return doc;
}

namespace {

struct Headline {
  const char* name;
  const char* stage;
  const char* meaning;
};

// What a user looks at first, one table per case type (docs/metrics.md has the definitions).
const std::vector<Headline>& headlines(const cases::SpreadingCase&) {
  static const std::vector<Headline> table = {
      {"psi", "final", "solid volume fraction of the layer (Eq. 14)"},
      {"xi", "final", "surface roughness over d50 (Eq. 15-16)"},
      {"coverage", "final", "fraction of the rays that hit a particle"},
      {"top_mean", "final", "mean height of the layer's surface above the bed"},
      {"alpha_range", "final", "coordination number, pairs within zmax (Fig. 13c)"},
      {"pi_uncorrected", "final", "projection index of the fines, Eq. 18-20 as printed"},
      {"gamma_f", "deposited", "vdW force over the weight of the pile (Eq. 17)"},
      {"gamma_e", "deposited", "vdW energy over the potential energy of the pile (Eq. 21)"},
      {"req_pairs_mean", "deposited", "Rbar_eq of the particle pairs (Eq. 24)"},
      {"lambda", "deposited", "coarse over fine particles in the pile"}};
  return table;
}

const std::vector<Headline>& headlines(const cases::ReposeCase&) {
  static const std::vector<Headline> table = {
      {"repose_angle_2h_d", "final", "angle of repose, atan(2H/D)"},
      {"repose_angle_fit", "final", "angle of repose, fit of the heap's profile"},
      {"heap_height", "final", "heap height H"},
      {"heap_base_diameter", "final", "heap base diameter D"},
      {"repose_retained_fraction", "final", "fraction left within the cylinder's radius (clumping)"}};
  return table;
}

const std::vector<Headline>& headlines(const cases::AdhesionCase& c) {
  static const std::vector<Headline> escape = {
      {"critical_radius", "final", "critical radius: midway between the largest adhering and the smallest escaping radius"},
      {"critical_radius_analytic", "final", "critical radius of Eq. 12"},
      {"critical_radius_relative_error", "final", "simulated over Eq. 12, less 1"},
      {"escape_bracket_consistent", "final", "1 if no adhering radius lies above an escaping one"}};
  static const std::vector<Headline> tapoff = {
      {"adhered_particles", "final", "particles left on the plate"},
      {"adhered_fraction", "final", "fraction of the particles left on the plate"},
      {"largest_adhered_diameter", "final", "largest diameter left on the plate"}};
  return c.escape() ? escape : tapoff;
}

const std::vector<Headline>& headlines(const cases::SceneCase&) {
  static const std::vector<Headline> table = {
      {"pile_particles", "final", "particles"},
      {"mean_contact_count", "final", "contacts per particle"},
      {"slab_solid_fraction", "final", "solid fraction of the bed away from its floor and surface"},
      {"gamma_f", "final", "vdW force over the weight"},
      {"gamma_e", "final", "vdW energy over the potential energy"}};
  return table;
}

bool listed(const json& doc, const char* key, const std::string& stage) {
  for (const json& s : doc.value(key, json::array()))
    if (s == stage) return true;
  return false;
}

}  // namespace

std::string headline_text(const cases::CaseFile& c, const json& doc) {
  std::string out = "  " + doc.value("case_type", std::string("?")) + " case " + doc.value("case_id", std::string("?")) +
                    ", " + doc.value("solver", std::string("?")) + " run " + doc.value("run_status", std::string("?")) + ":\n";
  const json metrics = doc.value("metrics", json::array());
  char line[512];
  const auto& table = std::visit([](const auto& t) -> const std::vector<Headline>& { return headlines(t); }, c.spec);
  for (const Headline& h : table) {
    const std::string key = std::string(h.name) + "@" + h.stage;
    const json* found = nullptr;
    for (const json& m : metrics)
      if (m.value("name", "") == h.name && m.value("stage", "") == h.stage) found = &m;
    std::string value = "-", why;
    if (!found) {
      why = listed(doc, "missing_stages", h.stage) ? "not measured: no " + std::string(h.stage) + " snapshot"
            : listed(doc, "stages", h.stage)       ? std::string("not measured")
                                                   : "not measured: no " + std::string(h.stage) + " stage";
    } else if (!(*found)["value"].is_number()) {
      why = "undefined: " + found->value("note", std::string("no value"));
    } else {
      const double v = (*found)["value"].get<double>();
      const std::string unit = found->value("unit", std::string("1"));
      if (unit == "m") std::snprintf(line, sizeof line, "%.4g um", v * 1e6);
      else if (unit == "1") std::snprintf(line, sizeof line, "%.4g", v);
      else std::snprintf(line, sizeof line, "%.4g %s", v, unit.c_str());
      value = line;
    }
    std::snprintf(line, sizeof line, "  %-36s %-12s ", key.c_str(), value.c_str());
    out += line + std::string(h.meaning) + (why.empty() ? "" : " [" + why + "]") + "\n";
  }
  return out;
}

}  // namespace ff::measure
