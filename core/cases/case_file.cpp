#include "core/cases/case_file.hpp"

#include "core/io/canonical.hpp"

namespace ff::cases {

CaseFile parse_case(const json& document) {
  CaseFile out;
  out.canonical = json::object();
  ObjectReader root(document, "$", out.canonical);
  out.case_type = root.text("case_type", {}, {"scene", "spreading", "repose", "adhesion"});
  if (out.case_type == "scene") out.scene = read_scene(root);
  else if (out.case_type == "spreading") out.spreading = read_spreading(root);
  else if (out.case_type == "repose") out.repose = read_repose(root);
  else out.adhesion = read_adhesion(root);
  root.finish();
  out.case_id = io::document_digest(out.canonical);
  return out;
}

CaseFile load_case(const std::string& file) { return parse_case(io::load_json_file(file)); }

const CommonSpec& CaseFile::common() const {
  if (scene) return scene->common;
  if (spreading) return spreading->common;
  if (repose) return repose->common;
  return adhesion->common;
}


}  // namespace ff::cases
