#pragma once
#include <cstdint>
#include <optional>
#include <string>

#include "core/cases/psd.hpp"
#include "core/engine/engine.hpp"
#include "core/io/json_reader.hpp"
#include "core/world/world.hpp"

namespace ff::io {

// Settings every case type shares (docs/case_files.md).
struct TimestepSpec {
  std::optional<double> dt;  // explicit dt, s
  double safety = 0.2;       // else dt = safety * bound
  bool force = false;        // allow dt above the bound
};

struct OutputSpec {
  double interval = 0.0;  // snapshot interval, s (0 = only first and last)
  bool vtk = true;
  double progress_seconds = 2.0;  // wall-clock interval of progress lines
};

struct CommonSpec {
  std::string case_type;
  std::string name;
  std::int64_t seed = 1;
  model::Slots slots;
  TimestepSpec timestep;
  OutputSpec output;
  double skin = 0.0;  // 0 = engine default
  bool energy_ledger = true;
  double overlap_tolerance = 0.01;
};

// Case type `scene`: an explicit list of particles and walls.
struct SceneCase {
  CommonSpec common;
  World world;
  double duration = 0.0;
};

// The powder of the powder case types: a coarse and a fine table mixed at a fine volume
// fraction; species 0 is "coarse", species 1 "fine" (docs/case_files.md).
struct PowderSpec {
  cases::Psd coarse, fine;
  double fine_fraction = 0.0;  // Psi = V_fine / V_solid
  std::vector<model::Material> species;  // [coarse, fine]
  std::vector<model::Material> wall_materials;
  int wall_material = 0;  // index into wall_materials used by the case's walls
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);
  double d50 = 0.0;   // the coarse table's d50, the length unit of the geometry (STUDY.md)
  double d_max = 0.0;  // the largest diameter either table can give
};

// Deposition under gravity until the mean kinetic energy per particle is below a threshold.
struct DepositionSpec {
  double insertion_fraction = 0.2;  // solid fraction of the random insertion region
  double ke_threshold = 1e-15;      // J per particle
  double min_time = 2e-3, max_time = 0.3;  // s
};

// Case type `spreading` (STUDY.md Case 1). Lengths in m; x = 0 is the blade's front face at
// the start, the pile fills x in [0, pile_length], y is periodic over `width`, the bed is z = 0.
struct SpreadingCase {
  CommonSpec common;
  PowderSpec powder;
  std::string scale;
  DepositionSpec deposition;
  double pile_length = 0.0, width = 0.0;
  double pile_volume_factor = 0.40;  // pile solid volume = factor * pile_length^3
  double blade_thickness = 100e-6, blade_gap = 0.0, blade_speed = 0.025, blade_height = 0.0;
  int stages = 6;
  double stage_spacing = 0.0;  // blade travel between stages blade_1..blade_N
  double max_travel = 0.0;
  bool stop_after_deposition = false;  // the force-ratio sweep: deposition only
  double sampling_trailing_margin = 0.0;  // sampling ends this far behind the final blade back
  double sampling_height = 0.0;           // hb
  double comoving_threshold = 0.9;        // moving with the blade: vx > threshold * speed
  double ahead_window = 0.0;  // spreading ends when no particle is within this of the blade's front
  double bed_length = 0.0;  // the domain's x extent ahead of the blade's front face
  double insertion_height = 0.0;
};

// Case type `repose` (STUDY.md Case 2): lifted cylinder centred at the origin on the bed.
struct ReposeCase {
  CommonSpec common;
  PowderSpec powder;
  std::string scale;
  DepositionSpec deposition;
  double cylinder_radius = 0.0;
  std::int64_t particle_count = 0;
  double lift_speed = 0.01;
  double cylinder_height = 0.0, insertion_height = 0.0;
  double domain_half_width = 0.0;
  double bin_width = 0.0, fit_low = 0.1, fit_high = 0.9;
};

// Case type `adhesion` (STUDY.md Case 3): (a) the escape test, (b) the tap-off twin.
struct AdhesionCase {
  CommonSpec common;
  PowderSpec powder;
  std::string scale;
  std::string mode;  // "escape" or "tapoff"
  // escape: particles at zero gap on the bed, gravity off, launched with W_g(r)
  std::vector<double> escape_radii;
  int refine_rounds = 2, radii_per_round = 12;
  double reference_gravity = 9.81;
  double escape_time = 0.05;  // s, the longest a round runs
  // tapoff: a sparse layer settles on the plate, which then moves away at tap_speed
  DepositionSpec deposition;
  std::int64_t particle_count = 0;
  double coverage = 0.15;  // projected area fraction of the layer
  double tap_speed = 7e-3, tap_time = 2e-3;  // the tap runs without gravity (docs/case_files.md)
};

// A validated case: its canonical form (sorted keys, SI units, defaults filled) and its id.
struct CaseFile {
  json canonical;
  std::string case_id;  // 16 hex digits of a 64-bit FNV-1a hash of canonical.dump()
  std::string case_type;
  std::optional<SceneCase> scene;
  std::optional<SpreadingCase> spreading;
  std::optional<ReposeCase> repose;
  std::optional<AdhesionCase> adhesion;

  const CommonSpec& common() const;
};

// Where shipped data (data/psd/<name>.csv) is found: $FINEFLOW_DATA, else the source tree.
std::string data_dir();

// Validates a parsed case document; throws CaseError naming the JSON path on bad input.
CaseFile parse_case(const json& document);
CaseFile load_case(const std::string& file);

std::string hash_canonical(const json& canonical);

// The dt a case will use, and the engine options, given the engine's bound.
EngineOptions engine_options(const CommonSpec& common, const model::TimestepBound& bound);

}  // namespace ff::io
