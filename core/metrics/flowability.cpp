// gamma_f = sum F_i,vdW(z0) / W_p, gamma_e = sum E_i,vdW / sum m_i g h_i   (Eq. 17, 21)
#include "core/metrics/flowability.hpp"

#include "core/model/adhesion.hpp"

namespace ff::metrics {

std::vector<VdwInteraction> pile_interactions(const Particles& p, const std::vector<ClosePair>& pairs,
                                              const std::vector<char>& in_pile,
                                              const std::vector<model::Material>& species,
                                              const Wall* bed, const model::Material& bed_material) {
  std::vector<VdwInteraction> out;
  for (const ClosePair& c : pairs) {
    if (!in_pile[c.a] || !in_pile[c.b]) continue;
    const model::MixedMaterial m = model::mix(species.at(p.species[c.a]), species.at(p.species[c.b]));
    out.push_back({c.req, m.hamaker, m.z0, false});
  }
  if (bed)
    for (std::size_t i = 0; i < p.size(); ++i) {
      double gap = 0.0;
      if (!in_pile[i] || !wall_gap(*bed, p.x[i], p.radius[i], gap)) continue;
      if (gap > model::vdw_range(p.radius[i])) continue;
      const model::MixedMaterial m = model::mix(species.at(p.species[i]), bed_material);
      out.push_back({p.radius[i], m.hamaker, m.z0, true});
    }
  return out;
}

Flowability flowability(const Particles& p, const std::vector<char>& in_pile,
                        const std::vector<VdwInteraction>& interactions, double gravity,
                        const Vec3& bed_point, const Vec3& bed_normal) {
  Flowability f;
  for (const VdwInteraction& k : interactions) {
    f.force_sum += model::vdw_force(k.hamaker, k.req, k.z0, k.z0);  // the maximum, at z = z0
    f.well_depth_sum += model::vdw_well_depth(k.hamaker, k.req, k.z0);
    ++f.interactions;
    f.bed_interactions += k.with_bed;
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!in_pile[i]) continue;
    ++f.particles;
    f.weight += p.mass[i] * gravity;
    f.gravity_energy += p.mass[i] * gravity * (p.x[i] - bed_point).dot(bed_normal);
  }
  f.gamma_f = f.weight > 0.0 ? f.force_sum / f.weight : std::nan("");
  f.gamma_e = f.gravity_energy > 0.0 ? f.well_depth_sum / f.gravity_energy : std::nan("");
  return f;
}

}  // namespace ff::metrics
