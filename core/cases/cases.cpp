#include "core/cases/cases.hpp"

namespace ff::cases {

RunSummary run_case(const CaseFile& c, io::RunFolder& folder, io::RunRecord& record, const RunControl& control) {
  return std::visit([&](const auto& spec) { return run(spec, folder, record, control); }, c.spec);
}

bool supports_checkpoints(const CaseFile& c) {
  return std::visit([](const auto& spec) { return supports_checkpoints(spec); }, c.spec);
}

World initial_world(const CaseFile& c) {
  return std::visit([](const auto& spec) { return initial_world(spec); }, c.spec);
}

Engine first_engine(const CaseFile& c, const World& initial) {
  // the functions the runners start with: scene_engine names overlapping particles by index
  if (const auto* scene = std::get_if<SceneCase>(&c.spec)) return scene_engine(*scene);
  return make_engine(initial, c.common());
}

PlannedSteps planned_steps(const CaseFile& c, const World& initial, double dt) {
  return std::visit([&](const auto& spec) { return planned_steps(spec, initial, dt); }, c.spec);
}

std::optional<std::vector<std::string>> measured_stages(const CaseFile& c) {
  return std::visit([](const auto& spec) { return measured_stages(spec); }, c.spec);
}

const PowderSpec* powder(const CaseFile& c) {
  return std::visit([](const auto& spec) { return powder(spec); }, c.spec);
}

}  // namespace ff::cases
