#include "core/search/neighbour_list.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/threads/team.hpp"

namespace ff {

double max_pair_cutoff(const Particles& p, const model::Laws& laws, double skin) {
  double r_max = 0.0;
  for (double r : p.radius) r_max = std::max(r_max, r);
  return pair_cutoff(laws, r_max, r_max, skin);
}

CellGrid::CellGrid(const Particles& p, const PeriodicBox& box, double cell_size) {
  periodic = box.periodic;
  for (int k = 0; k < 3; ++k) {
    double lo = box.lo[k], hi = box.hi[k];
    if (!periodic[k]) {
      lo = hi = p.size() ? p.x[0][k] : 0.0;
      for (const Vec3& x : p.x) {
        lo = std::min(lo, x[k]);
        hi = std::max(hi, x[k]);
      }
    } else if (hi - lo < 2.0 * cell_size) {
      throw std::invalid_argument("periodic length along axis " + std::to_string(k) + " (" +
                                  std::to_string(hi - lo) + " m) is shorter than twice the "
                                  "neighbour cut-off (" + std::to_string(cell_size) + " m)");
    }
    const double extent = hi - lo;
    cells[k] = std::max(1, int(std::floor(extent / cell_size)));
    if (!periodic[k]) cells[k] = std::min(cells[k] + 1, 1 << 20);
    origin[k] = lo;
    cell_length[k] = periodic[k] ? extent / cells[k] : cell_size;
  }
}

std::array<int, 3> CellGrid::coordinates(const Vec3& x) const {
  std::array<int, 3> c{};
  for (int k = 0; k < 3; ++k) {
    int i = int(std::floor((x[k] - origin[k]) / cell_length[k]));
    c[k] = std::clamp(i, 0, cells[k] - 1);
  }
  return c;
}

std::vector<std::pair<int, int>> CellGrid::neighbours(const std::array<int, 3>& c) const {
  std::vector<std::pair<int, int>> out;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const std::array<int, 3> d{dx, dy, dz};
        std::array<int, 3> n{};
        std::array<int, 3> wrap{0, 0, 0};
        bool inside = true;
        for (int k = 0; k < 3; ++k) {
          n[k] = c[k] + d[k];
          if (n[k] < 0 || n[k] >= cells[k]) {
            if (!periodic[k]) { inside = false; break; }
            wrap[k] = n[k] < 0 ? -1 : 1;  // the neighbour lies one period away
            n[k] -= wrap[k] * cells[k];
          }
        }
        if (!inside) continue;
        const std::pair<int, int> entry{linear(n), image_code(wrap[0], wrap[1], wrap[2])};
        if (std::find(out.begin(), out.end(), entry) == out.end()) out.push_back(entry);
      }
  return out;
}

void NeighbourList::build(const Particles& p, const PeriodicBox& box,
                          const std::vector<Wall>& walls, double time, const model::Laws& laws,
                          double skin, int threads) {
  const int n = int(p.size());
  if (threads <= 0) threads = threads_set() > 0 ? threads_set() : threads_available();
  const Vec3 length = box.length();
  for (int sz = -1; sz <= 1; ++sz)
    for (int sy = -1; sy <= 1; ++sy)
      for (int sx = -1; sx <= 1; ++sx)
        shifts[image_code(sx, sy, sz)] = Vec3(sx * length.x(), sy * length.y(), sz * length.z());

  row_begin.assign(n + 1, 0);
  partner.clear();
  image.clear();
  if (n > 0) {
    const CellGrid grid(p, box, max_pair_cutoff(p, laws, skin));
    const int total_cells = grid.cells[0] * grid.cells[1] * grid.cells[2];
    std::vector<int> cell_of(n), cell_begin(total_cells + 1, 0), members(n);
    for (int i = 0; i < n; ++i) {
      cell_of[i] = grid.linear(grid.coordinates(p.x[i]));
      ++cell_begin[cell_of[i] + 1];
    }
    for (int c = 0; c < total_cells; ++c) cell_begin[c + 1] += cell_begin[c];
    {
      std::vector<int> fill(cell_begin.begin(), cell_begin.end() - 1);
      for (int i = 0; i < n; ++i) members[fill[cell_of[i]]++] = i;
    }
    std::vector<std::vector<std::pair<int, int>>> stencil(total_cells);
    for (int i = 0; i < n; ++i)
      if (stencil[cell_of[i]].empty()) stencil[cell_of[i]] = grid.neighbours(grid.coordinates(p.x[i]));
    struct Found {
      double gap;
      int j, code;
      bool operator<(const Found& o) const { return gap != o.gap ? gap < o.gap : j != o.j ? j < o.j : code < o.code; }
    };
    // Rows are independent: the threads find runs of kRun rows, each into its own part, and the
    // parts are joined in row order, so the list is the same for any thread count.
    struct Part {
      std::vector<int> partner;
      std::vector<std::uint8_t> image;
    };
    constexpr int kRun = 256;
    std::vector<Part> parts((n + kRun - 1) / kRun);
    Team::shared().run(n > kRun ? threads : 1, int(parts.size()), nullptr, [&](Claims& claims) {
      std::vector<Found> found;
      for (int r; (r = claims.next()) >= 0; claims.done()) {
        Part& part = parts[r];
        for (int i = r * kRun; i < std::min(n, (r + 1) * kRun); ++i) {
          found.clear();
          for (const auto& [cell, code] : stencil[cell_of[i]]) {
            const Vec3 s = shifts[code];
            for (int m = cell_begin[cell]; m < cell_begin[cell + 1]; ++m) {
              const int j = members[m];
              if (j <= i) continue;
              const double cut = pair_cutoff(laws, p.radius[i], p.radius[j], skin);
              const double d2 = (p.x[j] + s - p.x[i]).squaredNorm();
              if (d2 < cut * cut) found.push_back({std::sqrt(d2) - p.radius[i] - p.radius[j], j, code});
            }
          }
          // Nearest first (a fixed order: gap, then partner, then image); the pair pass's order
          // sorts each block's pairs by kind and keeps this order within a kind.
          std::sort(found.begin(), found.end());
          for (const auto& [gap, j, code] : found) {
            part.partner.push_back(j);
            part.image.push_back(std::uint8_t(code));
          }
          row_begin[i + 1] = int(found.size());  // a count until the prefix sum below
        }
      }
    });
    for (int i = 0; i < n; ++i) row_begin[i + 1] += row_begin[i];
    partner.reserve(row_begin[n]);
    image.reserve(row_begin[n]);
    for (const Part& part : parts) {
      partner.insert(partner.end(), part.partner.begin(), part.partner.end());
      image.insert(image.end(), part.image.begin(), part.image.end());
    }
  }

  column_begin.assign(n + 1, 0);
  for (int j : partner) ++column_begin[j + 1];
  for (int i = 0; i < n; ++i) column_begin[i + 1] += column_begin[i];
  pair_column.assign(partner.size(), 0);
  {
    std::vector<int> fill(column_begin.begin(), column_begin.end() - 1);
    for (int q = 0; q < int(partner.size()); ++q) pair_column[q] = fill[partner[q]]++;
  }

  wall_begin.assign(n + 1, 0);
  wall_index.clear();
  for (int i = 0; i < n; ++i) {
    for (int w = 0; w < int(walls.size()); ++w) {
      if (!walls[w].active) continue;
      if (walls[w].reach_distance(p.x[i], time) < wall_cutoff(laws, walls[w], p.radius[i], skin))
        wall_index.push_back(w);
    }
    wall_begin[i + 1] = int(wall_index.size());
  }
}

std::vector<std::pair<int, int>> brute_force_pairs(const Particles& p, const PeriodicBox& box,
                                                   const model::Laws& laws, double skin) {
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < int(p.size()); ++i)
    for (int j = i + 1; j < int(p.size()); ++j) {
      const double cut = pair_cutoff(laws, p.radius[i], p.radius[j], skin);
      if (box.minimum_image(p.x[j] - p.x[i]).squaredNorm() < cut * cut) out.emplace_back(i, j);
    }
  return out;
}

}  // namespace ff
