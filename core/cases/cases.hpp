#pragma once
#include "core/cases/case_file.hpp"

namespace ff::cases {

// Runs any case type into its run folder; spreading, repose and tap-off write checkpoints and
// resume from one (scene and the escape test are short and run again from the start).
RunSummary run_case(const CaseFile& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control);
bool supports_checkpoints(const CaseFile& c);

// The world a case starts from (particles generated and placed), e.g. for its timestep bound.
World initial_world(const CaseFile& c);

// The most steps a run of the case can take, phase by phase, at timestep dt: each phase's budget
// (a settling phase stops earlier once at rest, the spreading once no particle is ahead of the
// blade), and those steps times the particles they move. What a cluster job sizes its time by.
struct PlannedSteps {
  std::vector<std::pair<std::string, std::int64_t>> phases;
  double particle_steps = 0.0;
  std::int64_t total() const;
};
PlannedSteps planned_steps(const CaseFile& c, const World& initial, double dt);

}  // namespace ff::cases
