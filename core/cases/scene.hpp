#pragma once
#include <string>

#include "core/cases/common.hpp"
#include "core/io/provenance.hpp"
#include "core/io/run_folder.hpp"

namespace ff::cases {

// Case type `scene`: an explicit list of particles and walls.
struct SceneCase {
  CommonSpec common;
  World world;
  double duration = 0.0;
};
SceneCase read_scene(ObjectReader& root);



// Case type `scene`: runs the explicit scene for its duration, writing a snapshot every
// output interval (stages t0000, t0001, ... and `final`) and the energy ledger.
RunSummary run_scene(const SceneCase& scene, io::RunFolder& folder, io::RunRecord& record);

}  // namespace ff::cases
