#include "core/cases/cases.hpp"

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

}  // namespace ff::cases
