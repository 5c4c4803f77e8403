#pragma once
#include "core/cases/powder_case.hpp"

namespace ff::cases {

// Case type `spreading` (docs/study.md Case 1). Lengths in m; x = 0 is the blade's front face at
// the start, the pile fills x in [0, pile_length], y is periodic over `width`, the bed is z = 0.
struct SpreadingCase {
  static constexpr const char* kType = "spreading";
  CommonSpec common;
  PowderSpec powder;
  std::string scale;
  DepositionSpec deposition;
  double pile_length = 0.0, width = 0.0;
  double pile_volume_factor = 0.40;  // pile solid volume = factor * pile_length^3
  double blade_thickness = 100e-6, blade_gap = 0.0, blade_speed = 0.025, blade_height = 0.0;
  int blade_material = 0;  // index into powder.materials (in their order): the blade's (and the gap closure's)
  double blade_edge_radius = 0.0;  // the blade's edges rounded with this radius; 0 = square
  int stages = 6;
  double stage_spacing = 0.0;  // blade travel between stages blade_1..blade_N
  double max_travel = 0.0;
  bool stop_after_deposition = false;  // the force-ratio sweep: deposition only
  double sampling_trailing_margin = 0.0;  // sampling ends this far behind the final blade back
  double sampling_height = 0.0;           // hb
  double comoving_threshold = 0.9;        // moving with the blade: vx > threshold * speed
  double ahead_window = 0.0;  // spreading ends when no particle is within this of the blade's front
  double bed_length = 0.0;  // the domain's x extent ahead of the blade's front face
  double insertion_height = 0.0;

  static SpreadingCase read(ObjectReader& root);
};

// The stages a spreading run writes, in order: `inserted`, `deposited`, then (unless it stops
// after deposition) `blade_1`..`blade_N` and `final` (kFinalStage).
struct SpreadingStages {
  static constexpr const char* inserted = "inserted";
  static constexpr const char* deposited = "deposited";
  static std::string blade(int k) { return "blade_" + std::to_string(k); }
  static bool is_blade(const std::string& stage) { return stage.rfind("blade_", 0) == 0; }
};

// Case type `spreading` (docs/study.md Case 1, docs/case_files.md): pile inserted and settled in the
// container (stages `inserted`, `deposited`), container walls removed, blade moving at V with
// gap dg (stages `blade_1`..`blade_N`, `final`) until no particle is ahead of the blade or the
// maximum travel; run.json records which (`end_reason`). Checkpointed; measured from
// `deposited` on.
RunSummary run(const SpreadingCase& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control);
inline bool supports_checkpoints(const SpreadingCase&) { return true; }
PlannedSteps planned_steps(const SpreadingCase& c, const World& initial, double dt);
std::optional<std::vector<std::string>> measured_stages(const SpreadingCase& c);
inline const PowderSpec* powder(const SpreadingCase& c) { return &c.powder; }

// The world at insertion: particles of the mixture placed without overlap in the container,
// bed, blade, gap closure and front wall.
World initial_world(const SpreadingCase& c);

// The end of deposition: the container's front wall and gap closure removed, the blade moving at
// V from the world's time until it has travelled the maximum travel. (Call walls_changed() on
// the engine after.)
void start_blade(World& world, const SpreadingCase& c);

}  // namespace ff::cases
