#pragma once
// The JSON shapes several file formats share, each with its one reader and one writer: a
// material, a wall with its motion (the 3-vector is json_reader's). Every format that holds one of them (case files,
// snapshots, the exported initial world, checkpoints) goes through these, so the formats cannot
// drift apart in what they accept or write (docs/architecture.md, "Layers").
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/io/json_reader.hpp"
#include "core/model/contact_model.hpp"
#include "core/world/walls.hpp"

namespace ff::io {

// ---- material: {density, modulus, restitution, stiffness_ratio, friction, rolling_friction,
// hamaker, z0} in SI (docs/case_files.md)

// The material with its name (the exported world's species and wall materials).
json material_json(const model::Material& m);
// A case file's material object (units allowed, defaults model::Material's, ranges checked,
// unknown keys refused); `name` is the key it is defined under.
model::Material read_material(ObjectReader& r, const std::string& name);

// ---- wall with its motion
//
// The forms a wall takes (docs/case_files.md, docs/formats.md):
//   CaseFile  name (default "wall<index>"), type, geometry at t = 0, material (a name), adhesion
//             (default: planes only), active (true), motion {velocity, start, end} (all optional;
//             end -1 = never stops); units allowed; written by the canonical form while read.
//   Snapshot  name, type, geometry at its pose at the snapshot's time, the velocity at that time,
//             active: what a reader of a snapshot needs (read motionless, at that pose).
//   World     `fineflow case --initial-world`: name, type, geometry at t = 0, material (an index
//             into the wall materials), adhesion, active, motion {velocity, start, end (null =
//             never stops)}. Read by yade_cases (Python); read here for the round-trip test.
//   State     a checkpoint's dynamic part: name, active, velocity, start, end (null = never
//             stops); read onto the case's wall of that name.
// Every form but CaseFile holds plain SI numbers (read with ObjectReader in Units::si_only) and
// ignores keys it does not use, as the snapshot readers always did.
enum class WallForm { CaseFile, Snapshot, World, State };

// The wall in `form`; Snapshot writes the pose and velocity at `time`. A rotated box has no
// World form (std::invalid_argument).
json wall_json(const Wall& w, WallForm form, double time = 0.0);

struct WallReadOptions {
  int index = 0;                                          // CaseFile: the default name
  const std::map<std::string, int>* material_index = nullptr;  // CaseFile: material names
};
// Reads the wall `r` holds in `form` into `w`: for State `w` is the case's wall, checked by name,
// and only its activity and motion are replaced; else `w` is filled from scratch.
void read_wall(ObjectReader& r, WallForm form, Wall& w, const WallReadOptions& options = {});

// The motion {velocity, start, end (null = never stops)} of the World and State forms.
json motion_json(const WallMotion& m);

}  // namespace ff::io
