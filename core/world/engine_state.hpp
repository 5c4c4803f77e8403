#pragma once
#include <cstdint>
#include <utility>
#include <vector>

#include "core/model/contact_model.hpp"

namespace ff {

// What the engine carries beyond the World, as plain data: the energies it reports, the
// dissipation it tallies and its checkpoint. Kept here, below the engine, so the file formats
// (io) can write them without depending on the engine.

// The energy ledger: what is stored now and what has been dissipated or put in since the
// start. Balance: stored() + dissipated() - wall_work is constant (up to integration error).
struct EnergyLedger {
  double kinetic_translational = 0.0, kinetic_rotational = 0.0, gravitational = 0.0;
  double elastic_normal = 0.0, elastic_shear = 0.0, elastic_rolling = 0.0, vdw_potential = 0.0;
  double dissipated_normal_dashpot = 0.0, dissipated_shear_dashpot = 0.0;
  double dissipated_sliding = 0.0, dissipated_rolling = 0.0;
  double wall_work = 0.0;  // work done on the particles by moving walls

  double stored() const {
    return kinetic_translational + kinetic_rotational + gravitational + elastic_normal +
           elastic_shear + elastic_rolling + vdw_potential;
  }
  double dissipated() const {
    return dissipated_normal_dashpot + dissipated_shear_dashpot + dissipated_sliding +
           dissipated_rolling;
  }
  // Conserved total: initial stored energy plus wall work.
  double balance() const { return stored() + dissipated() - wall_work; }
};

// What the contacts did in a step, accumulated in a fixed order (deterministic): the energy
// each mechanism dissipated, and the work moving walls did on the particles (not a dissipation).
struct EnergyTally {
  double normal_dashpot = 0.0, shear_dashpot = 0.0, sliding = 0.0, rolling = 0.0, wall_work = 0.0;
  void add(const EnergyTally& o) {
    normal_dashpot += o.normal_dashpot;
    shear_dashpot += o.shear_dashpot;
    sliding += o.sliding;
    rolling += o.rolling;
    wall_work += o.wall_work;
  }
  // One contact's dissipation (the pair pass and the wall contacts share it).
  void add_dissipation(const model::ContactForces& out) {
    normal_dashpot += out.normal_dashpot;
    shear_dashpot += out.shear_dashpot;
    sliding += out.sliding;
    rolling += out.rolling_slip;
  }
};

// A pair of particles touching at the engine's last force evaluation, with the force it applied
// there (Engine::touching_contacts): what the contact files show (docs/formats.md).
struct PairContact {
  std::int64_t id_a = 0, id_b = 0;  // the particles' ids; a is the pair's row particle
  Vec3 a = Vec3::Zero();            // a's centre, wrapped into the box as the snapshots write it
  Vec3 b = Vec3::Zero();            // b's centre at its image nearest a (a + the pair's separation)
  Vec3 normal = Vec3::Zero();       // unit, from a to b
  Vec3 force_on_b = Vec3::Zero();   // normal + tangential, N; a gets its opposite
  double normal_force = 0.0;        // force_on_b . normal, N (compression positive)
  double overlap = 0.0;             // Ra + Rb - |b - a|, m
};

// What the next step depends on beyond the World (particles incl. forces, walls, time): the
// contact history keyed by particle ids, the dissipation tallies and the counters. Taken right
// after a list rebuild, it restores an engine that continues bit-identically (the rebuilt list
// depends only on the positions and the particle order, which the World carries).
struct EngineCheckpoint {
  std::vector<std::pair<std::uint64_t, model::ContactHistory>> pair_history;  // oriented by id
  std::vector<std::pair<std::uint64_t, model::ContactHistory>> wall_history;  // id << 16 | wall
  EnergyTally tally;
  std::int64_t steps = 0, rebuilds = 0;
};

}  // namespace ff
