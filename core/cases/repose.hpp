#pragma once
#include "core/cases/powder_case.hpp"

namespace ff::cases {

// Case type `repose` (STUDY.md Case 2): particles inserted in an open cylinder on the bed and
// settled (stage `filled`), the cylinder lifted until its bottom edge clears the heap by the
// largest diameter, the heap settled again (`final`).
RunSummary run_repose(const io::ReposeCase& c, io::RunFolder& folder, io::RunRecord& record,
                      const RunControl& control);
World repose_world(const io::ReposeCase& c);

}  // namespace ff::cases
