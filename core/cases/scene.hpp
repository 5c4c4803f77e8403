#pragma once
#include <optional>
#include <string>
#include <vector>

#include "core/cases/common.hpp"
#include "core/io/provenance.hpp"
#include "core/io/run_folder.hpp"

namespace ff::cases {

// Case type `scene`: an explicit list of particles and walls.
struct SceneCase {
  static constexpr const char* kType = "scene";
  CommonSpec common;
  World world;
  double duration = 0.0;

  static SceneCase read(ObjectReader& root);
};

// make_engine for a scene: its particles and walls are the case file's, in order (particle id =
// index), so an initial overlap is refused naming their JSON paths.
Engine scene_engine(const SceneCase& scene);

// The stages a scene writes: t0000 at the start, t0001, ... every output interval, then `final`.
std::string scene_stage(int index);

// What every case type provides (cases.hpp dispatches to them). A scene: its world as the case
// file gives it; run for its duration, writing a snapshot every output interval and the energy
// ledger; short, so no checkpoints (`control` is not used); every snapshot is measured
// (std::nullopt: the stages are those the run wrote); no powder.
World initial_world(const SceneCase& scene);
RunSummary run(const SceneCase& scene, io::RunFolder& folder, io::RunRecord& record, const RunControl& control);
inline bool supports_checkpoints(const SceneCase&) { return false; }
PlannedSteps planned_steps(const SceneCase& scene, const World& initial, double dt);
inline std::optional<std::vector<std::string>> measured_stages(const SceneCase&) { return std::nullopt; }
inline const PowderSpec* powder(const SceneCase&) { return nullptr; }

}  // namespace ff::cases
