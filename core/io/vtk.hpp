#pragma once
#include <string>
#include <vector>

#include "core/world/world.hpp"

namespace ff::io {

// ParaView output: particles as points (radius, id, species, velocity, angular velocity; use a
// Glyph filter scaled by radius) and walls as polygons, one .vtp each per stage, and a .pvd
// collection over the stages.
void write_particles_vtp(const std::string& file, const World& world);
void write_walls_vtp(const std::string& file, const World& world);

class PvdCollection {
 public:
  explicit PvdCollection(std::string file) : file_(std::move(file)) {}
  void add(double time, int part, const std::string& relative_file);
  void write() const;

 private:
  std::string file_;
  struct Entry { double time; int part; std::string file; };
  std::vector<Entry> entries_;
};

}  // namespace ff::io
