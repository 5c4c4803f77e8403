#pragma once
// The world a case starts from, exported for other solvers (`fineflow case --initial-world` and
// `--contact-coefficients`; docs/formats.md, docs/case_files.md): the one writer of each. The
// particles themselves go into a snapshot (snapshot.hpp).
#include <string>

#include "core/io/json_reader.hpp"
#include "core/model/contact_model.hpp"
#include "core/world/world.hpp"

namespace ff::io {

// What a snapshot header leaves out of a world: the materials, the mixed materials of the
// profile (species x species, species x wall material) and per wall its material, vdW flag and
// motion (times in s; `end` null = never stops).
json world_json(const World& w, model::Profile profile);

// Every contact's coefficients as the engine computes them (model::pair_coefficients and
// wall_coefficients of the profile's mixed materials), one CSV row per particle pair and per
// particle and wall, so another solver needs no copy of the mixing rules or Eq. 1-7 and 5.
// N (N - 1) / 2 rows: for the small cases the YADE paper profile runs. Throws
// std::runtime_error naming the file when it cannot be written.
void write_contact_coefficients(const std::string& file, const World& w, model::Profile profile);

}  // namespace ff::io
