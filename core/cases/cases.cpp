#include "core/cases/cases.hpp"

#include <cmath>

#include "core/cases/adhesion.hpp"
#include "core/cases/repose.hpp"
#include "core/cases/spreading.hpp"

namespace ff::cases {

RunSummary run_case(const CaseFile& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control) {
  if (c.scene) return run_scene(*c.scene, folder, record);
  if (c.spreading) return run_spreading(*c.spreading, folder, record, control);
  if (c.repose) return run_repose(*c.repose, folder, record, control);
  return run_adhesion(*c.adhesion, folder, record, control);
}

bool supports_checkpoints(const CaseFile& c) {
  return c.spreading || c.repose || (c.adhesion && c.adhesion->mode == "tapoff");
}

World initial_world(const CaseFile& c) {
  if (c.scene) return c.scene->world;
  if (c.spreading) return spreading_world(*c.spreading);
  if (c.repose) return repose_world(*c.repose);
  if (c.adhesion->mode == "escape") return escape_world(*c.adhesion, c.adhesion->escape_radii);
  return tapoff_world(*c.adhesion);
}

std::int64_t PlannedSteps::total() const {
  std::int64_t n = 0;
  for (const auto& phase : phases) n += phase.second;
  return n;
}

PlannedSteps planned_steps(const CaseFile& c, const World& initial, double dt) {
  const auto steps = [dt](double seconds) { return std::int64_t(std::ceil(seconds / dt - 1e-9)); };
  PlannedSteps plan;
  const double particles = double(initial.particles.size());
  const auto add = [&](const std::string& phase, std::int64_t n, double moved) {
    plan.phases.emplace_back(phase, n);
    plan.particle_steps += double(n) * moved;
  };
  if (c.scene) {
    add("scene", steps(c.scene->duration), particles);
  } else if (c.spreading) {
    const SpreadingCase& s = *c.spreading;
    add("deposition", steps(s.deposition.max_time), particles);
    if (!s.stop_after_deposition) add("spreading", steps(s.max_travel / s.blade_speed), particles);
  } else if (c.repose) {
    const ReposeCase& r = *c.repose;
    add("fill", steps(r.deposition.max_time), particles);
    // the lift clears the column's top by d_max; the column is no taller than its insertion
    add("lift", steps((r.insertion_height + r.powder.d_max) / r.lift_speed), particles);
    add("heap", steps(r.deposition.max_time), particles);
  } else if (c.adhesion->mode == "escape") {
    // round 0 launches the listed radii, each refinement round radii_per_round new ones (each
    // round's dt is taken as round 0's: the refined radii lie inside round 0's bracket)
    const AdhesionCase& a = *c.adhesion;
    for (int k = 0; k <= a.refine_rounds; ++k)
      add("round_" + std::to_string(k), steps(a.escape_time), k == 0 ? particles : double(a.radii_per_round));
  } else {
    const AdhesionCase& a = *c.adhesion;
    add("layer", steps(a.deposition.max_time), particles);
    add("tap", steps(a.tap_time), particles);
  }
  return plan;
}

}  // namespace ff::cases
