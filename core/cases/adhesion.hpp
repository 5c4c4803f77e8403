#pragma once
#include "core/cases/powder_case.hpp"

namespace ff::cases {

// Case type `adhesion` (docs/study.md Case 3): (a) the escape test, (b) the tap-off twin.
struct AdhesionCase {
  static constexpr const char* kType = "adhesion";
  CommonSpec common;
  PowderSpec powder;
  std::string scale;
  std::string mode;  // "escape" or "tapoff"
  // escape: particles at zero gap on the bed, gravity off, launched with W_g(r)
  std::vector<double> escape_radii;
  int refine_rounds = 2, radii_per_round = 12;
  double reference_gravity = 9.81;
  double escape_time = 0.05;  // s, the longest a round runs
  // tapoff: a sparse layer settles on the plate, which then moves away at tap_speed
  DepositionSpec deposition;
  std::int64_t particle_count = 0;
  double coverage = 0.15;  // projected area fraction of the layer
  double tap_speed = 7e-3, tap_time = 2e-3;  // the tap runs without gravity (docs/case_files.md)

  bool escape() const { return mode == "escape"; }
  static AdhesionCase read(ObjectReader& root);
};

// The stages an adhesion run writes, in order. escape: `round_0`..`round_K` (each round's
// particles as it ended), `final` (kFinalStage: the last round again). tapoff: `settled`,
// `final`.
struct AdhesionStages {
  static std::string round(int k) { return "round_" + std::to_string(k); }
  static constexpr const char* settled = "settled";
};

// Case type `adhesion` (docs/study.md Case 3). `escape`: rounds of particles launched from the bed
// with W_g(r), refined around the critical radius (stages round_0.., final); rounds last
// milliseconds, so no checkpoints. `tapoff`: a sparse layer settles on the plate (`settled`), the
// plate moves away at the tap speed (`final`, the stage measured); checkpointed.
RunSummary run(const AdhesionCase& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control);
inline bool supports_checkpoints(const AdhesionCase& c) { return !c.escape(); }
PlannedSteps planned_steps(const AdhesionCase& c, const World& initial, double dt);
std::optional<std::vector<std::string>> measured_stages(const AdhesionCase& c);
inline const PowderSpec* powder(const AdhesionCase& c) { return &c.powder; }
// The escape test's round 0 (its listed radii) or the tap-off's layer.
World initial_world(const AdhesionCase& c);

// Outcome of one escape round: per radius, +1 escaped, -1 adhered, 0 undecided at the time limit.
struct EscapeRound {
  std::vector<double> radii;
  std::vector<int> outcome;
};
// Runs one round of the escape test in `engine`'s world layout (see escape_world).
World escape_world(const AdhesionCase& c, const std::vector<double>& radii);
World tapoff_world(const AdhesionCase& c);
EscapeRound run_escape_round(Engine& engine, const AdhesionCase& c, const std::vector<double>& radii);

}  // namespace ff::cases
