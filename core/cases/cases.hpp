#pragma once
#include "core/cases/case_file.hpp"

namespace ff::cases {

// Runs any case type into its run folder; spreading, repose and tap-off write checkpoints and
// resume from one (scene and the escape test are short and run again from the start).
RunSummary run_case(const CaseFile& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control);
bool supports_checkpoints(const CaseFile& c);

// The world a case starts from (particles generated and placed), e.g. for its timestep bound.
World initial_world(const CaseFile& c);

}  // namespace ff::cases
