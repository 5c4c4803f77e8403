#pragma once
#include <string>

#include "core/io/case_file.hpp"
#include "core/io/provenance.hpp"
#include "core/io/run_folder.hpp"

namespace ff::cases {

struct RunSummary {
  std::int64_t steps = 0;
  double simulated_time = 0.0;
  double wall_seconds = 0.0;
  double particle_steps_per_second = 0.0;
  std::vector<std::string> stages;
};

// The engine for a case's world, with its dt (explicit or safety x bound), checked against
// the bound with an error naming the case field.
Engine make_engine(World world, const io::CommonSpec& common);

// Case type `scene`: runs the explicit scene for its duration, writing a snapshot every
// output interval (stages t0000, t0001, ... and `final`) and the energy ledger.
RunSummary run_scene(const io::SceneCase& scene, io::RunFolder& folder, io::RunRecord& record);

}  // namespace ff::cases
