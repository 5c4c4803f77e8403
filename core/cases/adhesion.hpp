#pragma once
#include "core/cases/powder_case.hpp"

namespace ff::cases {

// Case type `adhesion` (STUDY.md Case 3). `escape`: rounds of particles launched from the bed
// with W_g(r), refined around the critical radius (stages round_0.., final). `tapoff`: a sparse
// layer settles on the plate (`settled`), the plate moves away at the tap speed (`final`).
RunSummary run_adhesion(const io::AdhesionCase& c, io::RunFolder& folder, io::RunRecord& record,
                        const RunControl& control);

// Outcome of one escape round: per radius, +1 escaped, -1 adhered, 0 undecided at the time limit.
struct EscapeRound {
  std::vector<double> radii;
  std::vector<int> outcome;
};
// Runs one round of the escape test in `engine`'s world layout (see escape_world).
World escape_world(const io::AdhesionCase& c, const std::vector<double>& radii);
World tapoff_world(const io::AdhesionCase& c);
EscapeRound run_escape_round(Engine& engine, const io::AdhesionCase& c, const std::vector<double>& radii);

}  // namespace ff::cases
