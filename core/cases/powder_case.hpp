#pragma once
#include <chrono>
#include <string>
#include <vector>

#include "core/cases/deposition.hpp"
#include "core/cases/scene.hpp"
#include "core/io/case_file.hpp"

namespace ff::cases {

// A world with a powder case's species (0 coarse, 1 fine), wall materials and gravity, and the
// given domain; no particles or walls yet.
World powder_world(const io::PowderSpec& powder, const PeriodicBox& box);

// Adds particles with ids 0, 1, ... in the order given, at rest.
void add_particles(World& world, const std::vector<double>& diameters, const std::vector<int>& species,
                   const std::vector<Vec3>& positions);

// The index of the wall named `name` (the case runners name their walls; docs/case_files.md).
int wall_index(const World& world, const std::string& name);

// Writes the named stages of a run and keeps their list (and a series row each) for run.json.
class StageLog {
 public:
  StageLog(io::RunFolder& folder, io::RunRecord& record) : folder_(folder), record_(record) {}
  void write(const Engine& engine, const std::string& stage);
  const std::vector<std::string>& stages() const { return stages_; }

 private:
  io::RunFolder& folder_;
  io::RunRecord& record_;
  std::vector<std::string> stages_;
};

// Settles to the case's kinetic-energy threshold and records the outcome in run.json under
// `deposition.<phase>`; not settling by max_time is recorded and printed, never hidden.
SettleResult settle_phase(Engine& engine, const io::DepositionSpec& spec, const std::string& phase,
                          double progress_seconds, io::RunRecord& record);

// The summary of a finished run from the engine's counters and the wall time since `start`.
using Clock = std::chrono::steady_clock;
RunSummary summarise(const Engine& engine, Clock::time_point start, const StageLog& log);

}  // namespace ff::cases
