#include "core/metrics/particle_set.hpp"

#include <cmath>
#include <numbers>

#include "core/search/neighbour_list.hpp"
#include "core/model/sphere.hpp"

namespace ff::metrics {

Particles particles_from_snapshot(const io::Snapshot& s) {
  Particles p;
  for (const io::SnapshotParticle& r : s.particles) {
    const double volume = model::sphere_volume(r.radius);
    p.add(r.id, r.species, r.radius, r.mass / volume, r.x, r.v, r.w);
    p.mass.back() = r.mass;  // exact, not recomputed from the density
  }
  return p;
}

const Wall* find_wall(const std::vector<Wall>& walls, const std::string& name) {
  for (const Wall& w : walls)
    if (w.name == name) return &w;
  return nullptr;
}

std::vector<ClosePair> close_pairs(const Particles& p, const PeriodicBox& box) {
  // The engine's list with the vdW slot on and no skin holds every pair with d < Ra + Rb +
  // Req/4; a skin of a part in 1e9 of the smallest radius keeps pairs exactly at zmax.
  double r_min = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) r_min = i ? std::min(r_min, p.radius[i]) : p.radius[i];
  model::Laws laws;
  laws.adhesion = true;
  NeighbourList list;
  list.build(p, box, {}, 0.0, laws, 1e-9 * r_min);
  std::vector<ClosePair> out;
  for (int a = 0; a < int(p.size()); ++a)
    for (int q = list.row_begin[a]; q < list.row_begin[a + 1]; ++q) {
      const int b = list.partner[q];
      const double d = (p.x[b] + list.shift(q) - p.x[a]).norm();
      const double ra = p.radius[a], rb = p.radius[b];
      const double req = ra * rb / (ra + rb);
      const double gap = d - ra - rb;
      if (gap <= model::vdw_range(req)) out.push_back({a, b, gap, req, d});
    }
  return out;
}

bool wall_gap(const Wall& wall, const Vec3& x, double radius, double& gap) {
  if (!wall.active) return false;
  Vec3 normal;
  double distance = 0.0;
  if (!wall.surface_distance(x, 0.0, normal, distance)) return false;
  gap = distance - radius;
  return true;
}

namespace {
// Per particle, the pairs and active walls whose surface gap passes `counts(gap, req)`.
template <class Counts>
std::vector<int> neighbour_counts(const Particles& p, const std::vector<ClosePair>& pairs,
                                  const std::vector<Wall>& walls, Counts counts) {
  std::vector<int> count(p.size(), 0);
  for (const ClosePair& c : pairs)
    if (counts(c.gap, c.req)) {
      ++count[c.a];
      ++count[c.b];
    }
  for (std::size_t i = 0; i < p.size(); ++i)
    for (const Wall& w : walls) {
      double gap = 0.0;
      if (wall_gap(w, p.x[i], p.radius[i], gap) && counts(gap, p.radius[i])) ++count[i];
    }
  return count;
}
}  // namespace

std::vector<int> contact_counts(const Particles& p, const std::vector<ClosePair>& pairs,
                                const std::vector<Wall>& walls) {
  return neighbour_counts(p, pairs, walls, [](double gap, double) { return gap < 0.0; });
}

std::vector<int> interaction_counts(const Particles& p, const std::vector<ClosePair>& pairs,
                                    const std::vector<Wall>& walls) {
  return neighbour_counts(p, pairs, walls, [](double gap, double req) { return gap <= model::vdw_range(req); });
}

}  // namespace ff::metrics
