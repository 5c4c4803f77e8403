#pragma once
#include <chrono>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/cases/common.hpp"
#include "core/cases/deposition.hpp"
#include "core/cases/psd.hpp"
#include "core/io/checkpoint.hpp"
#include "core/io/provenance.hpp"
#include "core/io/run_folder.hpp"

namespace ff::cases {


// The powder of the powder case types: a coarse and a fine table mixed at a fine volume
// fraction; species 0 is "coarse", species 1 "fine" (docs/case_files.md).
struct PowderSpec {
  Psd coarse, fine;
  double fine_fraction = 0.0;  // Psi = V_fine / V_solid
  std::vector<model::Material> species;  // [coarse, fine]
  std::map<std::string, model::Material> materials;  // by name; a wall's material index counts in this order
  int wall_material = 0;  // index into materials (in their order) used by the case's walls
  std::vector<model::Material> wall_materials() const;  // the materials in index order (the World's)
  const model::Material& walls_material() const;        // the one of wall_material
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);
  double d50 = 0.0;   // the coarse table's d50, the length unit of the geometry (docs/study.md)
  double d_max = 0.0;  // the largest diameter either table can give
};

// Deposition under gravity until the mean kinetic energy per particle is below a threshold.
struct DepositionSpec {
  double insertion_fraction = 0.2;  // solid fraction of the random insertion region
  double ke_threshold = 1e-15;      // J per particle
  double min_time = 2e-3, max_time = 0.3;  // s
};

// The keys of the powder case types: materials, powders (coarse and fine: psd, material),
// fine_fraction (refused above 0 unless `fines_allowed`), wall_material, gravity.
PowderSpec read_powder(ObjectReader& root, const std::string& default_coarse, bool fines_allowed,
                       const Vec3& default_gravity = Vec3(0.0, 0.0, -9.81));
// The `deposition` object; `default_threshold` is the case type's kinetic-energy threshold.
DepositionSpec read_deposition(ObjectReader& root, double default_threshold);
// `scale`: smoke, quick (default) or paper; each case type sizes its domain from it.
std::string read_scale(ObjectReader& root);

// A world with a powder case's species (0 coarse, 1 fine), wall materials and gravity, and the
// given domain; no particles or walls yet.
World powder_world(const PowderSpec& powder, const PeriodicBox& box);

// Adds particles with ids 0, 1, ... in the order given, at rest.
void add_particles(World& world, const std::vector<double>& diameters, const std::vector<int>& species,
                   const std::vector<Vec3>& positions);

// The index of the wall named `name` (the case runners name their walls; docs/case_files.md).
int wall_index(const World& world, const std::string& name);

// The engine a run starts with: fresh from `initial` or, when resuming, the checkpoint's.
Engine start_engine(World initial, const CommonSpec& common, const RunControl& control);

using Clock = std::chrono::steady_clock;

// Writes the named stages of a run and keeps their list (and a series row each) in run.json,
// and writes checkpoints with the runner's state and this segment's counts when they are due.
class StageLog {
 public:
  // `start`: when the runner began (this segment's compute time counts from there).
  StageLog(io::RunFolder& folder, io::RunRecord& record, const RunControl& control, Clock::time_point start);
  void write(const Engine& engine, const std::string& stage);
  const std::vector<std::string>& stages() const { return stages_; }
  // Call after every step; `state` gives the runner's phase and counters when a checkpoint is due.
  void after_step(const Engine& engine, const std::function<json()>& state);
  // This segment so far: the steps from the one it started at, the particle-steps, compute time.
  io::RunSegment segment(const Engine& engine) const;

 private:
  io::RunFolder& folder_;
  io::RunRecord& record_;
  io::Checkpointer* checkpointer_;
  std::vector<std::string> stages_;
  Clock::time_point start_;
  std::int64_t first_step_ = 0;
};

// Settles to the case's kinetic-energy threshold and records the outcome in run.json under
// `deposition.<phase>`; not settling by max_time is recorded and printed, never hidden.
// Resumable: settling counts from (start_time, start_step), checkpoints go through `log`.
SettleResult settle_phase(Engine& engine, const DepositionSpec& spec, const std::string& phase,
                          double progress_seconds, io::RunRecord& record, StageLog& log, const json& state);

// The summary of a finished run from the engine's counters and the log's segment.
RunSummary summarise(const Engine& engine, const StageLog& log);

}  // namespace ff::cases
