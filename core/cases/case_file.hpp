#pragma once
#include <optional>
#include <string>

#include "core/cases/adhesion.hpp"
#include "core/cases/repose.hpp"
#include "core/cases/scene.hpp"
#include "core/cases/spreading.hpp"

namespace ff::cases {

// A validated case: its canonical form (sorted keys, SI units, defaults filled) and its id.
struct CaseFile {
  json canonical;
  std::string case_id;  // 16 hex digits of a 64-bit FNV-1a hash of canonical.dump()
  std::string case_type;
  std::optional<SceneCase> scene;
  std::optional<SpreadingCase> spreading;
  std::optional<ReposeCase> repose;
  std::optional<AdhesionCase> adhesion;

  const CommonSpec& common() const;
};

// Validates a parsed case document; throws CaseError naming the JSON path on bad input.
CaseFile parse_case(const json& document);
CaseFile load_case(const std::string& file);

}  // namespace ff::cases
