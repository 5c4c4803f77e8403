#pragma once
#include <vector>

#include "core/metrics/particle_set.hpp"

namespace ff::metrics {

// One vdW interaction of a pile (surface gap <= zmax = Req/4, overlap included): its equivalent
// radius and mixed Hamaker constant and cut-off (core/model: A = sqrt(A1 A2), z0 the mean).
struct VdwInteraction {
  double req, hamaker, z0;
  bool with_bed;
};

// The interactions among the pile's particles (both in the pile) and between pile particles
// and the bed plane (a particle of infinite radius: Req = R). `bed` may be null (no bed).
std::vector<VdwInteraction> pile_interactions(const Particles& p, const std::vector<ClosePair>& pairs,
                                              const std::vector<char>& in_pile,
                                              const std::vector<model::Material>& species,
                                              const Wall* bed, const model::Material& bed_material);

// gamma_f = sum A Req / (6 z0^2) / sum m g and gamma_e = sum E_vdW / sum m g h (Eq. 17, 21),
// h = centre elevation above the bed plane (bed_point, bed_normal).
struct Flowability {
  double gamma_f = 0.0, gamma_e = 0.0;
  double force_sum = 0.0, well_depth_sum = 0.0;  // N, J
  double weight = 0.0, gravity_energy = 0.0;     // N, J
  int interactions = 0, bed_interactions = 0, particles = 0;
};
Flowability flowability(const Particles& p, const std::vector<char>& in_pile,
                        const std::vector<VdwInteraction>& interactions, double gravity,
                        const Vec3& bed_point, const Vec3& bed_normal);

}  // namespace ff::metrics
