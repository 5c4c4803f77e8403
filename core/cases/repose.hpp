#pragma once
#include "core/cases/powder_case.hpp"

namespace ff::cases {

// Case type `repose` (docs/study.md Case 2): lifted cylinder centred at the origin on the bed.
struct ReposeCase {
  static constexpr const char* kType = "repose";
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

  static ReposeCase read(ObjectReader& root);
};

// The stages a repose run writes, in order: `inserted`, `filled`, `lifted`, `final` (kFinalStage).
struct ReposeStages {
  static constexpr const char* inserted = "inserted";
  static constexpr const char* filled = "filled";
  static constexpr const char* lifted = "lifted";
};

// Case type `repose` (docs/study.md Case 2): particles inserted in an open cylinder on the bed and
// settled (stage `filled`), the cylinder lifted until its bottom edge clears the heap by the
// largest diameter (`lifted`), the heap settled again (`final`, the stage measured).
// Checkpointed.
RunSummary run(const ReposeCase& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control);
inline bool supports_checkpoints(const ReposeCase&) { return true; }
PlannedSteps planned_steps(const ReposeCase& c, const World& initial, double dt);
inline std::optional<std::vector<std::string>> measured_stages(const ReposeCase&) {
  return std::vector<std::string>{kFinalStage};
}
inline const PowderSpec* powder(const ReposeCase& c) { return &c.powder; }
World initial_world(const ReposeCase& c);

}  // namespace ff::cases
