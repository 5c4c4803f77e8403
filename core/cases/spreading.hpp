#pragma once
#include "core/cases/powder_case.hpp"

namespace ff::cases {

// Case type `spreading` (STUDY.md Case 1, docs/case_files.md): pile inserted and settled in the
// container (stages `inserted`, `deposited`), container walls removed, blade moving at V with
// gap dg (stages `blade_1`..`blade_N`, `final`) until no particle is ahead of the blade or the
// maximum travel; run.json records which (`end_reason`).
RunSummary run_spreading(const io::SpreadingCase& c, io::RunFolder& folder, io::RunRecord& record,
                         const RunControl& control);

// The world at insertion: particles of the mixture placed without overlap in the container,
// bed, blade, gap closure and front wall.
World spreading_world(const io::SpreadingCase& c);

// The end of deposition: the container's front wall and gap closure removed, the blade moving at
// V from the world's time until it has travelled the maximum travel. (Call walls_changed() on
// the engine after.)
void start_blade(World& world, const io::SpreadingCase& c);

}  // namespace ff::cases
