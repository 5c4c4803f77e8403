#pragma once
#include "core/cases/scene.hpp"

namespace ff::cases {

// Runs any case type into its run folder.
RunSummary run_case(const io::CaseFile& c, io::RunFolder& folder, io::RunRecord& record);

// The world a case starts from (particles generated and placed), e.g. for its timestep bound.
World initial_world(const io::CaseFile& c);

}  // namespace ff::cases
