#pragma once
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/model/contact_model.hpp"
#include "core/world/particles.hpp"
#include "core/world/periodic_box.hpp"
#include "core/world/walls.hpp"

namespace ff {

// Cut-off of a pair or wall candidate in the list: contact + the law's range + skin.
inline double pair_cutoff(const model::Laws& laws, double ra, double rb, double skin) {
  return ra + rb + model::interaction_range(laws, ra * rb / (ra + rb)) + skin;
}
inline double wall_cutoff(const model::Laws& laws, const Wall& wall, double r, double skin) {
  return r + (wall.adhesion ? model::interaction_range(laws, r) : 0.0) + skin;
}

// Cell grid over the particles: cells at least `cell_size` wide, periodic axes wrapped.
struct CellGrid {
  std::array<int, 3> cells{1, 1, 1};
  Vec3 origin = Vec3::Zero();
  Vec3 cell_length = Vec3::Ones();
  std::array<bool, 3> periodic{false, false, false};

  CellGrid(const Particles& p, const PeriodicBox& box, double cell_size);
  std::array<int, 3> coordinates(const Vec3& x) const;
  int linear(const std::array<int, 3>& c) const { return (c[2] * cells[1] + c[1]) * cells[0] + c[0]; }
  // Distinct neighbouring cells of c (itself included), each with its periodic image code.
  std::vector<std::pair<int, int>> neighbours(const std::array<int, 3>& c) const;
};

// Image codes: one of 27 lattice shifts (-1, 0, +1 periods per axis).
inline int image_code(int sx, int sy, int sz) { return (sx + 1) + 3 * (sy + 1) + 9 * (sz + 1); }

// Verlet list: a half list (each pair once, under its lower index) in CSR form with its
// transpose, and the particle-wall candidates. A function of the positions, the walls and the
// cut-offs alone: the contacts' history and the pairs' constants are the engine's. Built from
// positions wrapped into the box; between builds positions are not wrapped, so each pair keeps
// the periodic image shift it was found with.
class NeighbourList {
 public:
  std::vector<int> row_begin;  // size n + 1; pairs of particle i: [row_begin[i], row_begin[i+1])
  std::vector<int> partner;
  std::vector<std::uint8_t> image;  // image code of the partner's shift
  // transpose: particle j's column slots [column_begin[j], column_begin[j+1]) hold the pairs
  // where it is the partner, in pair order; pair q's slot is pair_column[q]
  std::vector<int> column_begin;
  std::vector<int> pair_column;
  std::vector<int> wall_begin;  // wall candidates of particle i: [wall_begin[i], wall_begin[i+1])
  std::vector<int> wall_index;
  std::array<Vec3, 27> shifts{};

  // `threads`: how many threads find the rows (the list is the same for any count); 0: as
  // threads_set() says, else threads_available() (core/threads/team.hpp).
  void build(const Particles& p, const PeriodicBox& box, const std::vector<Wall>& walls,
             double time, const model::Laws& laws, double skin, int threads = 0);

  std::size_t pair_count() const { return partner.size(); }
  Vec3 shift(int pair) const { return shifts[image[pair]]; }
};

// Largest list cut-off any pair of the particles can need (sizes the cells).
double max_pair_cutoff(const Particles& p, const model::Laws& laws, double skin);

// Every pair (i < j) within the list cut-off, by testing all pairs under the minimum image:
// the oracle the cell search is tested against.
std::vector<std::pair<int, int>> brute_force_pairs(const Particles& p, const PeriodicBox& box,
                                                   const model::Laws& laws, double skin);

}  // namespace ff
