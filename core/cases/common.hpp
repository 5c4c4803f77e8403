#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/engine/engine.hpp"
#include "core/io/checkpoint.hpp"
#include "core/io/json_reader.hpp"
#include "core/io/provenance.hpp"
#include "core/io/run_folder.hpp"
#include "core/world/world.hpp"

namespace ff::cases {

using io::InputError;
using io::Dimension;
using io::json;
using io::non_negative;
using io::ObjectReader;
using io::positive;

// Settings every case type shares (docs/case_files.md).
struct TimestepSpec {
  std::optional<double> dt;  // explicit dt, s
  double safety = 0.2;       // else dt = safety * bound
  bool force = false;        // allow dt above the bound
};

struct OutputSpec {
  double interval = 0.0;  // snapshot interval, s (0 = only first and last)
  bool vtk = true;
  bool contacts = false;  // the touching pairs' forces at each stage (vtk/<stage>_contacts.vtp)
  double progress_seconds = 2.0;  // wall-clock interval of progress lines
};

struct CommonSpec {
  std::string case_type;
  std::string name;
  std::int64_t seed = 1;
  model::Laws laws;
  TimestepSpec timestep;
  OutputSpec output;
  double skin = 0.0;  // 0 = engine default
  bool energy_ledger = true;
  double overlap_tolerance = 0.01;
};

// What a finished run reports (run.json): the run's totals and what this segment of it ran
// (its checkpoints are the command's to count).
struct RunSummary {
  std::int64_t steps = 0;  // the run's, over all its segments
  double simulated_time = 0.0;
  io::RunSegment segment;
  std::vector<std::string> stages;
};

// The stage every run ends with (snapshots/final.csv).
inline constexpr const char* kFinalStage = "final";

// How a run is driven: where checkpoints go, and the checkpoint it resumes from (if any; its
// world is the case's world with the checkpoint's state laid over it).
struct RunControl {
  io::Checkpointer* checkpointer = nullptr;
  const io::Checkpoint* resume = nullptr;
};

// The most steps a run of the case can take, phase by phase, at timestep dt: each phase's budget
// (a settling phase stops earlier once at rest, the spreading once no particle is ahead of the
// blade), and those steps times the particles they move. What a cluster job sizes its time by.
struct PlannedSteps {
  std::vector<std::pair<std::string, std::int64_t>> phases;
  double particle_steps = 0.0;
  std::int64_t total() const;
  // adds a phase of `seconds` at timestep dt, moving `particles`
  void add(const std::string& phase, double seconds, double dt, double particles);
};

// The powder of the powder case types (powder_case.hpp); a scene has none.
struct PowderSpec;

// The keys every case type shares: name, seed, model, timestep, output, engine.
CommonSpec read_common(ObjectReader& root, const std::string& case_type);

// The case's `materials` by name (default: one "steel" with the default properties).
std::map<std::string, model::Material> read_materials(ObjectReader& root);
const model::Material& find_material(const std::map<std::string, model::Material>& materials,
                                     const std::string& name, const std::string& path);


// A sub-object read with its own reader; absent means all defaults.
struct SubObject {
  const json empty = json::object();
  const json* object;
  ObjectReader reader;
  SubObject(ObjectReader& parent, const std::string& key)
      : object(parent.object(key, false)),
        reader(object ? *object : empty, parent.path_of(key), parent.canonical_slot(key)) {}
};

// Runs `make` (a step of building the case's world, e.g. a random insertion) with its failure
// refused as the case's, at `path`: the key that would let it succeed.
template <class Make>
auto refused_at(const std::string& path, Make&& make) {
  try {
    return make();
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path, e.what());
  }
}

// The dt a case will use, and the engine options, given the engine's bound.
EngineOptions engine_options(const CommonSpec& common, const model::TimestepBound& bound);

// The engine for a case's world, with its dt (explicit or safety x bound), checked against
// the bound with an error naming the case field.
Engine make_engine(World world, const CommonSpec& common);

// What run.json records of the engine a run made: dt, dt_critical, particles and the thread
// count it uses.
void record_engine(io::RunRecord& record, const Engine& engine);

}  // namespace ff::cases
