#pragma once
#include "core/cases/powder_case.hpp"

namespace ff::cases {

// Case type `repose` (STUDY.md Case 2): lifted cylinder centred at the origin on the bed.
struct ReposeCase {
  CommonSpec common;
  PowderSpec powder;
  std::string scale;
  DepositionSpec deposition;
  double cylinder_radius = 0.0;
  std::int64_t particle_count = 0;
  double lift_speed = 0.01;
  double cylinder_height = 0.0, insertion_height = 0.0;
  double domain_half_width = 0.0;
  double bin_width = 0.0, fit_low = 0.1, fit_high = 0.9;
};
ReposeCase read_repose(ObjectReader& root);

// Case type `repose` (STUDY.md Case 2): particles inserted in an open cylinder on the bed and
// settled (stage `filled`), the cylinder lifted until its bottom edge clears the heap by the
// largest diameter, the heap settled again (`final`).
RunSummary run_repose(const ReposeCase& c, io::RunFolder& folder, io::RunRecord& record,
                      const RunControl& control);
World repose_world(const ReposeCase& c);

}  // namespace ff::cases
