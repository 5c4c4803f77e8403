#include "core/model/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include "core/model/sphere.hpp"

namespace ff::model {

double collision_time(double stiffness, double effective_mass, double beta) {
  const double omega0 = std::sqrt(stiffness / effective_mass);
  return std::numbers::pi / (omega0 * std::sqrt(1.0 - beta * beta));
}

double restitution_from_damping_ratio(double beta) {
  return std::exp(-beta * std::numbers::pi / std::sqrt(1.0 - beta * beta));
}

namespace {

constexpr int kRadiusSamples = 24;

std::vector<double> radius_samples(const SpeciesRange& s) {
  std::vector<double> r;
  if (s.radius_max <= s.radius_min) return {s.radius_min};
  const double ratio = s.radius_max / s.radius_min;
  for (int i = 0; i <= kRadiusSamples; ++i)
    r.push_back(s.radius_min * std::pow(ratio, double(i) / kRadiusSamples));
  r.back() = s.radius_max;
  return r;
}

double sphere_mass(double r, double density) {
  return sphere_volume(r) * density;
}

struct Tracker {
  std::vector<ModeBound> modes;
  void offer(const std::string& mode, double omega, const std::string& where) {
    if (!(omega > 0.0)) return;
    for (auto& m : modes)
      if (m.mode == mode) {
        if (omega > m.omega) m = {mode, omega, 2.0 / omega, where};
        return;
      }
    modes.push_back({mode, omega, 2.0 / omega, where});
  }
};

std::string describe(const std::string& a, double ra, const std::string& b, double rb) {
  std::ostringstream s;
  s << a << " R=" << ra * 1e6 << " um with " << b;
  if (rb > 0.0) s << " R=" << rb * 1e6 << " um";
  return s.str();
}

}  // namespace

TimestepBound timestep_bound(const Laws& laws, const std::vector<SpeciesRange>& species,
                             const std::vector<Material>& wall_materials) {
  Tracker t;
  for (std::size_t i = 0; i < species.size(); ++i)
    for (std::size_t j = i; j < species.size(); ++j) {
      const MixedMaterial m = mix(species[i].material, species[j].material, laws.profile);
      for (double ra : radius_samples(species[i]))
        for (double rb : radius_samples(species[j])) {
          const double ma = sphere_mass(ra, species[i].material.density);
          const double mb = sphere_mass(rb, species[j].material.density);
          const ContactCoefficients c = pair_coefficients(m, ra, rb, ma, mb);
          const double mc = ma * mb / (ma + mb);
          const double ia = 0.4 * ma * ra * ra, ib = 0.4 * mb * rb * rb;
          const std::string where = describe(species[i].name, ra, species[j].name, rb);
          if (laws.normal) t.offer("normal", std::sqrt(c.kn / mc), where);
          if (laws.tangential)
            t.offer("tangential_rotation",
                    std::sqrt(c.ks * (1.0 / mc + ra * ra / ia + rb * rb / ib)), where);
          if (laws.rolling) t.offer("rolling", std::sqrt(c.kr * (1.0 / ia + 1.0 / ib)), where);
          if (laws.adhesion)
            t.offer("vdw", std::sqrt(vdw_stiffness(c.hamaker, c.req, c.z0) / mc), where);
        }
    }
  for (const Material& wall : wall_materials)
    for (const SpeciesRange& s : species) {
      const MixedMaterial m = mix(s.material, wall, laws.profile);
      for (double r : radius_samples(s)) {
        const double mass = sphere_mass(r, s.material.density);
        const ContactCoefficients c = wall_coefficients(m, r, mass);
        const double inertia = 0.4 * mass * r * r;
        const std::string where = describe(s.name, r, "wall " + wall.name, 0.0);
        if (laws.normal) t.offer("wall_normal", std::sqrt(c.kn / mass), where);
        if (laws.tangential)
          t.offer("wall_tangential_rotation", std::sqrt(c.ks * (1.0 / mass + r * r / inertia)),
                  where);
        if (laws.rolling) t.offer("wall_rolling", std::sqrt(c.kr / inertia), where);
        if (laws.adhesion)
          t.offer("wall_vdw", std::sqrt(vdw_stiffness(c.hamaker, c.req, c.z0) / mass), where);
      }
    }
  TimestepBound b;
  b.modes = t.modes;
  b.dt_critical = 0.0;
  for (const auto& m : b.modes)
    if (b.controlling.empty() || m.dt_critical < b.dt_critical) {
      b.dt_critical = m.dt_critical;
      b.controlling = m.mode;
    }
  if (b.modes.empty()) throw std::invalid_argument("timestep bound: no contact law is active");
  return b;
}

double cutoff_from_radius(double radius, double hamaker, double density, double gravity) {
  const double r4 = radius * radius * radius * radius;
  return 3.0 * hamaker * radius / (4.0 * std::numbers::pi * density * gravity * r4 + 8.0 * hamaker);
}

double critical_radius_from_cutoff(double z0, double hamaker, double density, double gravity) {
  // f(r) = 4 pi rho g z0 r^4 - 3 A r + 8 A z0 is convex with its minimum at r_m; the
  // critical radius is its root above r_m (below it the particle adheres).
  const double c4 = 4.0 * std::numbers::pi * density * gravity * z0;
  auto f = [&](double r) { return c4 * r * r * r * r - 3.0 * hamaker * r + 8.0 * hamaker * z0; };
  const double r_min = std::cbrt(3.0 * hamaker / (4.0 * c4));
  if (f(r_min) >= 0.0)
    throw std::invalid_argument("no particle radius adheres at this z0 (Eq. 12 has no root)");
  double lo = r_min, hi = 2.0 * r_min;
  while (f(hi) < 0.0) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double gravity_work_over_range(double radius, double density, double gravity) {
  return sphere_mass(radius, density) * gravity * vdw_range(radius);
}

}  // namespace ff::model
