#pragma once
#include <chrono>
#include <optional>
#include <string>

#include "core/io/json_reader.hpp"
#include "core/world/engine_state.hpp"
#include "core/world/world.hpp"

namespace ff::io {

constexpr int kCheckpointVersion = 1;

// A run's state at a step boundary right after a neighbour-list rebuild (docs/formats.md):
// the dynamic part of the World (particles with their forces, wall activity and motion,
// gravity, time), the engine's checkpoint (contact history, tallies, counters), the case
// runner's own state (phase and its counters) and the stages written so far. Doubles are
// written in JSON's shortest round-trip form, so a restore is exact. Random draws happen only
// while the world is generated, so no generator state is needed.
struct Checkpoint {
  std::string case_id;
  std::string code_commit;
  json runner;                 // the case runner's phase and counters
  std::vector<std::string> stages;
  json record;                 // run.json's data at the time
  World world;                 // dynamic parts only; the rest comes from the case
  EngineCheckpoint engine;
};

void write_checkpoint(const std::string& file, const Checkpoint& c);
// Reads a checkpoint and overlays its dynamic state on `world` (the case's initial world, which
// supplies species, materials, wall geometry and the box). A corrupt file, another version or
// a checkpoint of another case is refused with a CaseError naming the file and the mismatch.
Checkpoint read_checkpoint(const std::string& file, const std::string& expected_case_id, World world);

// Writes the run's checkpoint at most every `interval_seconds` of wall time (and, for tests,
// every `every_steps` steps), at the first list rebuild after it is due.
class Checkpointer {
 public:
  Checkpointer(std::string file, std::string case_id, double interval_seconds, std::int64_t every_steps);
  bool enabled() const { return !file_.empty(); }
  // Whether a checkpoint should be written now (call after every step; cheap): only right after
  // a neighbour-list rebuild (`at_rebuild`), the one moment a restore is exact.
  bool due(bool at_rebuild, std::int64_t step) const;
  void write(const World& world, const EngineCheckpoint& engine, const json& runner,
             const std::vector<std::string>& stages, const json& record);
  int written() const { return written_; }

 private:
  std::string file_, case_id_;
  double interval_;
  std::int64_t every_steps_, last_step_ = -1;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  int written_ = 0;
};

}  // namespace ff::io
