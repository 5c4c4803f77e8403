#pragma once
#include <string>
#include <variant>

#include "core/cases/adhesion.hpp"
#include "core/cases/repose.hpp"
#include "core/cases/scene.hpp"
#include "core/cases/spreading.hpp"

namespace ff::cases {

// The case types, by the `case_type` key each names as kType (the one list of them: the parser's
// allowed values and every dispatch in cases.hpp come from it). Each type's header holds all its
// knowledge: its keys (T::read), its world, run, planned steps, checkpoint support, stages and
// powder.
using CaseSpec = std::variant<SceneCase, SpreadingCase, ReposeCase, AdhesionCase>;

// A validated case: its canonical form (sorted keys, SI units, defaults filled) and its id.
struct CaseFile {
  json canonical;
  std::string case_id;  // 16 hex digits of a 64-bit FNV-1a hash of canonical.dump()
  std::string case_type;
  CaseSpec spec;

  const CommonSpec& common() const;
  // The case's spec if it is of type T, else null.
  template <class T> const T* as() const { return std::get_if<T>(&spec); }
};

// Validates a parsed case document; throws InputError naming the JSON path on bad input.
CaseFile parse_case(const json& document);
CaseFile load_case(const std::string& file);

// Runs `f`; a refusal it throws at a JSON path of the case ("$.particles[0]") is thrown again
// naming the case file as well ("FILE: $.particles[0]"), as load_case's are.
template <class F>
auto in_case_file(const std::string& file, F&& f) {
  try {
    return f();
  } catch (const InputError& e) {
    if (e.path().rfind("$", 0) != 0) throw;
    throw InputError(file + ": " + e.path(), e.reason());
  }
}

}  // namespace ff::cases
