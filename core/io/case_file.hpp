#pragma once
#include <cstdint>
#include <optional>
#include <string>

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

// A validated case: its canonical form (sorted keys, SI units, defaults filled) and its id.
struct CaseFile {
  json canonical;
  std::string case_id;  // 16 hex digits of a 64-bit FNV-1a hash of canonical.dump()
  std::string case_type;
  std::optional<SceneCase> scene;
};

// Validates a parsed case document; throws CaseError naming the JSON path on bad input.
CaseFile parse_case(const json& document);
CaseFile load_case(const std::string& file);

std::string hash_canonical(const json& canonical);

// The dt a case will use, and the engine options, given the engine's bound.
EngineOptions engine_options(const CommonSpec& common, const model::TimestepBound& bound);

}  // namespace ff::io
