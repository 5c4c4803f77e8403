#pragma once
#include <string>
#include <vector>

#include "core/model/contact_model.hpp"
#include "core/world/particles.hpp"
#include "core/world/periodic_box.hpp"
#include "core/world/walls.hpp"

namespace ff {

// Everything a simulation acts on: particles, walls, the domain and the materials.
struct World {
  Particles particles;
  std::vector<Wall> walls;
  PeriodicBox box;
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);
  std::vector<model::Material> species;        // one material per species
  std::vector<model::Material> wall_materials;
  double time = 0.0;
};

}  // namespace ff
