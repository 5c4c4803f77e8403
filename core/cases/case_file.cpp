#include "core/cases/case_file.hpp"

#include <utility>

#include "core/io/canonical.hpp"

namespace ff::cases {

namespace {

template <std::size_t... I> std::vector<std::string> type_names(std::index_sequence<I...>) {
  return {std::variant_alternative_t<I, CaseSpec>::kType...};
}

// The spec of the alternative whose kType is `type` (one the reader has already allowed).
template <std::size_t I = 0> CaseSpec read_spec(ObjectReader& root, const std::string& type) {
  using T = std::variant_alternative_t<I, CaseSpec>;
  if constexpr (I + 1 < std::variant_size_v<CaseSpec>)
    if (type != T::kType) return read_spec<I + 1>(root, type);
  return T::read(root);
}

}  // namespace

CaseFile parse_case(const json& document) {
  CaseFile out;
  out.canonical = json::object();
  ObjectReader root(document, "$", out.canonical);
  out.case_type = root.text("case_type", {}, type_names(std::make_index_sequence<std::variant_size_v<CaseSpec>>()));
  out.spec = read_spec(root, out.case_type);
  root.finish();
  out.case_id = io::document_digest(out.canonical);
  return out;
}

CaseFile load_case(const std::string& file) {
  const json document = io::load_json_file(file);
  return in_case_file(file, [&] { return parse_case(document); });  // which file, as well as where in it
}

const CommonSpec& CaseFile::common() const {
  return std::visit([](const auto& spec) -> const CommonSpec& { return spec.common; }, spec);
}

}  // namespace ff::cases
