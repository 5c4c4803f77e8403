#pragma once
#include <string>
#include <vector>

#include "core/model/contact_model.hpp"

namespace ff::model {

// Linear spring-dashpot closed forms (Eq. 4, 5): contact duration pi / omega_d and the
// restitution exp(-beta pi / sqrt(1 - beta^2)) (= e by construction of beta).
double collision_time(double stiffness, double effective_mass, double beta);
double restitution_from_damping_ratio(double beta);

// Eq. 13, one entry per stiff mode.
struct ModeBound {
  std::string mode;    // normal, tangential_rotation, rolling, vdw, and wall_* variants
  double omega;        // highest angular frequency of the mode, rad/s
  double dt_critical;  // 2 / omega
  std::string where;   // the pair that sets it (species and radii)
};

struct TimestepBound {
  std::vector<ModeBound> modes;
  double dt_critical;      // minimum over modes
  std::string controlling;  // mode name of the minimum
};

// A species as the input can make it: its material and radius range.
struct SpeciesRange {
  std::string name;
  Material material;
  double radius_min, radius_max;
};

// Eq. 13 over every pair of species and every wall material present, with radii scanned over
// each range (endpoints included), so the stiffest pair and lightest particle are covered.
TimestepBound timestep_bound(const Laws& laws, const std::vector<SpeciesRange>& species,
                             const std::vector<Material>& wall_materials);

// Eq. 12: the largest z0 at which a particle of radius r adheres to a flat wall,
// z0 = 3 A r / (4 pi rho g r^4 + 8 A).
double cutoff_from_radius(double radius, double hamaker, double density, double gravity);

// Inverse of Eq. 12: the critical (largest) adhering radius for a cut-off z0, the larger root
// of 4 pi rho g z0 r^4 - 3 A r + 8 A z0 = 0. Throws if no particle adheres at this z0.
double critical_radius_from_cutoff(double z0, double hamaker, double density, double gravity);

// The work of gravity over zmax = r/4 that the escape test launches a particle with (Eq. 9).
double gravity_work_over_range(double radius, double density, double gravity);

}  // namespace ff::model
