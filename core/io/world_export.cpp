#include "core/io/world_export.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "core/io/json_shapes.hpp"

namespace ff::io {

namespace {

json mixed_json(const model::MixedMaterial& m) {
  return {{"modulus", m.modulus},   {"modulus_b", m.modulus_b},   {"beta", m.beta},
          {"stiffness_ratio", m.stiffness_ratio}, {"friction", m.friction}, {"rolling_friction", m.rolling_friction},
          {"hamaker", m.hamaker},   {"z0", m.z0},                 {"shear_per_normal", m.shear_per_normal},
          {"shear_damping", m.shear_damping}};
}

}  // namespace

json world_json(const World& w, model::Profile profile) {
  json out = {{"species", json::array()}, {"wall_materials", json::array()}, {"walls", json::array()},
              {"gravity", vec3_json(w.gravity)}, {"particles", w.particles.size()}};
  for (const auto& m : w.species) out["species"].push_back(material_json(m));
  for (const auto& m : w.wall_materials) out["wall_materials"].push_back(material_json(m));
  out["mixed_materials"] = json::array(), out["wall_mixed_materials"] = json::array();
  for (const auto& a : w.species) {
    json pairs = json::array(), walls = json::array();
    for (const auto& b : w.species) pairs.push_back(mixed_json(model::mix(a, b, profile)));
    for (const auto& b : w.wall_materials) walls.push_back(mixed_json(model::mix(a, b, profile)));
    out["mixed_materials"].push_back(pairs), out["wall_mixed_materials"].push_back(walls);
  }
  for (const Wall& wall : w.walls) out["walls"].push_back(wall_json(wall, WallForm::World));
  return out;
}

void write_contact_coefficients(const std::string& file, const World& w, model::Profile profile) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot write " + file);
  out << "# fineflow-contact-coefficients {\"format\":\"fineflow-contact-coefficients\",\"version\":1}\n"
         "i,j,wall,kn,ks,eta_n,eta_s,kr,friction,rolling_friction,req,hamaker,z0,vdw_range\n";
  char line[512];
  auto row = [&](long i, long j, long wall, const model::ContactCoefficients& c) {
    std::snprintf(line, sizeof line, "%ld,%ld,%ld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", i,
                  j, wall, c.kn, c.ks, c.eta_n, c.eta_s, c.kr, c.friction, c.rolling_friction, c.req, c.hamaker, c.z0,
                  model::vdw_range(c.req));
    out << line;
  };
  const Particles& p = w.particles;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j)
      row(long(i), long(j), -1,
          model::pair_coefficients(model::mix(w.species[p.species[i]], w.species[p.species[j]], profile), p.radius[i],
                                   p.radius[j], p.mass[i], p.mass[j]));
    for (std::size_t k = 0; k < w.walls.size(); ++k)
      row(long(i), -1, long(k),
          model::wall_coefficients(model::mix(w.species[p.species[i]], w.wall_materials[w.walls[k].material], profile),
                                   p.radius[i], p.mass[i]));
  }
  if (!out.flush()) throw std::runtime_error("cannot write " + file);
}

}  // namespace ff::io
