#pragma once
#include <vector>

#include "core/io/snapshot.hpp"
#include "core/model/contact_model.hpp"
#include "core/world/particles.hpp"
#include "core/world/periodic_box.hpp"
#include "core/world/walls.hpp"

// The particle set every metric works on is the engine's own store (ff::Particles: positions,
// radii, species, masses, velocities) with the domain (ff::PeriodicBox), read from a snapshot,
// so the metrics use the same minimum image and neighbour search as the engine.
namespace ff::metrics {

// An axis-aligned region [lo, hi] (a sampling box, a footprint, ...).
struct Region {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
  Vec3 length() const { return hi - lo; }
};

Particles particles_from_snapshot(const io::Snapshot& snapshot);
// The box and walls of a snapshot are read by io::snapshot_box and io::snapshot_walls (the walls
// at their pose of the snapshot, at rest: evaluated at t = 0).
// The wall called `name`, or nullptr.
const Wall* find_wall(const std::vector<Wall>& walls, const std::string& name);

// One pair of particles within the vdW range of each other or closer (surface gap
// <= Req / 4, docs/model.md), found with the engine's neighbour list (core/search).
struct ClosePair {
  int a, b;
  double gap;  // surface gap (negative = overlap)
  double req;  // Ra Rb / (Ra + Rb)
  double distance;
};
std::vector<ClosePair> close_pairs(const Particles& p, const PeriodicBox& box);

// Surface gap between a particle and a wall (negative = overlap); false where the wall has no
// surface facing the particle (beside an open cylinder's height) or the wall is inactive.
bool wall_gap(const Wall& wall, const Vec3& x, double radius, double& gap);

// Mechanical contacts (overlap > 0) of each particle: particle pairs and active walls.
std::vector<int> contact_counts(const Particles& p, const std::vector<ClosePair>& pairs,
                                const std::vector<Wall>& walls);

// Interactions of each particle within the contact model's range (surface gap <= zmax, overlap
// included): every close pair (gap <= Req/4) and every active wall within R/4 (a wall is a
// particle of infinite radius: Req = R). These are the paper's (PFC's) contacts.
std::vector<int> interaction_counts(const Particles& p, const std::vector<ClosePair>& pairs,
                                    const std::vector<Wall>& walls);

}  // namespace ff::metrics
