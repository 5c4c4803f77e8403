#pragma once
#include <optional>
#include <string>
#include <vector>

#include "core/cases/case_file.hpp"

namespace ff::cases {

// A case of any type, each call handed to its type's own function (case_file.hpp's CaseSpec).

// Runs the case into its run folder; spreading, repose and tap-off write checkpoints and resume
// from one (scene and the escape test are short and run again from the start).
RunSummary run_case(const CaseFile& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control);
bool supports_checkpoints(const CaseFile& c);

// The world a case starts from (particles generated and placed), e.g. for its timestep bound.
World initial_world(const CaseFile& c);

// The engine a fresh run of the case starts its first step with, from its initial world: through
// the same checks the runners make before that step (the timestep bound, overlaps), refusals as
// InputErrors naming the JSON path. `fineflow case` builds it, so it refuses what a run would.
Engine first_engine(const CaseFile& c, const World& initial);

// The most steps a run of the case can take (PlannedSteps, common.hpp).
PlannedSteps planned_steps(const CaseFile& c, const World& initial, double dt);

// The stages `fineflow metrics` measures, in order; std::nullopt: every snapshot the run wrote
// (a scene's).
std::optional<std::vector<std::string>> measured_stages(const CaseFile& c);

// The powder of a powder case type; null for a scene.
const PowderSpec* powder(const CaseFile& c);

}  // namespace ff::cases
