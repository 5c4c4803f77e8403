#pragma once
#include <string>
#include <vector>

#include "core/io/json_reader.hpp"
#include "core/world/world.hpp"

namespace ff::io {

constexpr int kSnapshotVersion = 1;

// One particle row of the interchange format (docs/formats.md).
struct SnapshotParticle {
  std::int64_t id;
  int species;
  double radius, mass;
  Vec3 x, v, w;
};

struct Snapshot {
  json header;  // format, version, solver, stage, time, step, box, walls, species
  std::vector<SnapshotParticle> particles;
};

// Header for the world's state at `stage`.
json snapshot_header(const World& world, const std::string& stage, std::int64_t step,
                     const std::string& solver);
// Rows of the world, ordered by id, periodic positions wrapped.
std::vector<SnapshotParticle> snapshot_rows(const World& world);

void write_snapshot(const std::string& file, const Snapshot& snapshot);
// Reads and checks a snapshot; a corrupt file or unknown version is an InputError naming it.
Snapshot read_snapshot(const std::string& file);

// The header's box and walls, for every reader of snapshots (snapshot_world, the metrics): the
// walls at their pose of the snapshot, motionless, inactive ones included. A malformed entry is an
// InputError naming the file and the JSON path ("FILE header.walls[1].center").
PeriodicBox snapshot_box(const json& header, const std::string& file);
std::vector<Wall> snapshot_walls(const json& header, const std::string& file);

// The state a snapshot shows, as a World for output (VTK): particles, box, species names, and the
// walls where they stand (motionless; materials are defaults). `file` names it in errors.
World snapshot_world(const Snapshot& snapshot, const std::string& file);

}  // namespace ff::io
