#pragma once
#include <string>
#include <vector>

#include "core/world/engine_state.hpp"
#include "core/world/world.hpp"

namespace ff::io {

// ParaView output: particles as points (radius, id, species, velocity, angular velocity; use a
// Glyph filter scaled by radius) and walls as polygons, one .vtp each per stage, and a .pvd
// collection over the stages.
void write_particles_vtp(const std::string& file, const World& world);
void write_walls_vtp(const std::string& file, const World& world);
// The touching pairs as lines between their centres (PolyData, two points per contact), with
// cell arrays normal_force, tangential_force (magnitudes), force (on b), normal and overlap, and
// the particles' ids, and normal_force again at both ends of each line (point data, for a Tube
// filter's radius); a Tube coloured by normal_force shows the force chains.
void write_contacts_vtp(const std::string& file, const std::vector<PairContact>& contacts);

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
