#include "core/io/vtk.hpp"

#include <array>
#include <cmath>
#include <fstream>
#include <numbers>
#include <stdexcept>
#include <string>

#include "core/io/file_write.hpp"
#include "core/io/snapshot.hpp"

namespace ff::io {

namespace {

std::ofstream open(const std::string& file, const char* kind) {
  write_fault(kind, file);
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot write " + file);
  out.precision(9);
  return out;
}

void vector_array(std::ofstream& out, const char* name, const std::vector<Vec3>& values) {
  out << "<DataArray type=\"Float64\" Name=\"" << name << "\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Vec3& v : values) out << v[0] << ' ' << v[1] << ' ' << v[2] << '\n';
  out << "</DataArray>\n";
}

// A one-component array of `count` lines, line k holding value(k) as the stream prints it;
// `type` is its VTK name (Float64, Int64, Int32).
template <class F>
void scalar_array(std::ofstream& out, const char* type, const char* name, std::size_t count, const F& value) {
  out << "<DataArray type=\"" << type << "\" Name=\"" << name << "\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < count; ++k) out << value(k) << '\n';
  out << "</DataArray>\n";
}

}  // namespace

void write_particles_vtp(const std::string& file, const World& world) {
  const auto rows = snapshot_rows(world);
  std::vector<Vec3> x, v, w;
  for (const auto& r : rows) {
    x.push_back(r.x);
    v.push_back(r.v);
    w.push_back(r.w);
  }
  auto out = open(file, "vtk");
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "<PolyData>\n<Piece NumberOfPoints=\"" << rows.size()
      << "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
      << "<PointData Scalars=\"radius\">\n";
  scalar_array(out, "Float64", "radius", rows.size(), [&](std::size_t k) { return rows[k].radius; });
  scalar_array(out, "Int64", "id", rows.size(), [&](std::size_t k) { return rows[k].id; });
  scalar_array(out, "Int32", "species", rows.size(), [&](std::size_t k) { return rows[k].species; });
  vector_array(out, "velocity", v);
  vector_array(out, "angular_velocity", w);
  out << "</PointData>\n<Points>\n";
  vector_array(out, "position", x);
  out << "</Points>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  check_written(out, file);
}

void write_walls_vtp(const std::string& file, const World& world) {
  std::vector<Vec3> points;
  std::vector<std::vector<int>> polys;
  const Vec3 lo = world.box.lo, hi = world.box.hi;
  const double span = (hi - lo).norm();
  for (const Wall& wall : world.walls) {
    if (!wall.active) continue;
    const Vec3 shift = wall.motion.displacement(world.time);
    const int base = int(points.size());
    if (wall.type == WallType::Plane) {
      // a square patch of the domain's size around the point
      Vec3 a = wall.normal.unitOrthogonal(), b = wall.normal.cross(a);
      const Vec3 c = wall.point + shift;
      for (const auto& [s, t] : std::array<std::pair<double, double>, 4>{{{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}})
        points.push_back(c + 0.5 * span * (s * a + t * b));
      polys.push_back({base, base + 1, base + 2, base + 3});
    } else if (wall.type == WallType::Box) {
      // (a box with rounded edges is drawn as its envelope)
      for (int k = 0; k < 8; ++k) {
        const Vec3 corner((k & 1 ? 1 : -1) * wall.half_extents[0], (k & 2 ? 1 : -1) * wall.half_extents[1],
                          (k & 4 ? 1 : -1) * wall.half_extents[2]);
        points.push_back(wall.center + shift + wall.axes * corner);
      }
      const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
      for (const auto& f : faces) polys.push_back({base + f[0], base + f[1], base + f[2], base + f[3]});
    } else {
      const int segments = 48;
      for (int k = 0; k < segments; ++k) {
        const double a = 2.0 * std::numbers::pi * k / segments;
        const Vec3 rim = wall.center + shift + Vec3(wall.radius * std::cos(a), wall.radius * std::sin(a), 0.0);
        points.push_back(rim);
        points.push_back(rim + Vec3(0.0, 0.0, wall.height));
      }
      for (int k = 0; k < segments; ++k) {
        const int n = (k + 1) % segments;
        polys.push_back({base + 2 * k, base + 2 * n, base + 2 * n + 1, base + 2 * k + 1});
      }
    }
  }
  auto out = open(file, "vtk");
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "<PolyData>\n<Piece NumberOfPoints=\"" << points.size() << "\" NumberOfPolys=\"" << polys.size() << "\">\n<Points>\n";
  vector_array(out, "position", points);
  out << "</Points>\n<Polys>\n";
  scalar_array(out, "Int64", "connectivity", polys.size(), [&](std::size_t k) {
    std::string line;
    for (int i : polys[k]) line += std::to_string(i) + ' ';
    return line;
  });
  std::vector<std::size_t> offsets;
  for (const auto& p : polys) offsets.push_back((offsets.empty() ? 0 : offsets.back()) + p.size());
  scalar_array(out, "Int64", "offsets", offsets.size(), [&](std::size_t k) { return offsets[k]; });
  out << "</Polys>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  check_written(out, file);
}

void write_contacts_vtp(const std::string& file, const std::vector<PairContact>& contacts) {
  std::vector<Vec3> points, force, normal;
  for (const PairContact& c : contacts) {
    points.push_back(c.a);
    points.push_back(c.b);
    force.push_back(c.force_on_b);
    normal.push_back(c.normal);
  }
  auto out = open(file, "vtk");
  const auto scalars = [&](const char* type, const char* name, auto value) {
    scalar_array(out, type, name, contacts.size(), [&](std::size_t k) { return value(contacts[k]); });
  };
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "<PolyData>\n<Piece NumberOfPoints=\"" << points.size() << "\" NumberOfVerts=\"0\" NumberOfLines=\""
      << contacts.size() << "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  // each line's two ends carry its normal force too: a Tube filter varies its radius by a
  // point array (the ends are the line's own, so no value is averaged with another line's)
  out << "<PointData Scalars=\"normal_force\">\n";
  scalar_array(out, "Float64", "normal_force", points.size(), [&](std::size_t k) { return contacts[k / 2].normal_force; });
  out << "</PointData>\n<CellData Scalars=\"normal_force\">\n";
  scalars("Float64", "normal_force", [](const PairContact& c) { return c.normal_force; });
  scalars("Float64", "tangential_force",
          [](const PairContact& c) { return (c.force_on_b - c.normal_force * c.normal).norm(); });
  vector_array(out, "force", force);
  vector_array(out, "normal", normal);
  scalars("Float64", "overlap", [](const PairContact& c) { return c.overlap; });
  scalars("Int64", "id_a", [](const PairContact& c) { return c.id_a; });
  scalars("Int64", "id_b", [](const PairContact& c) { return c.id_b; });
  out << "</CellData>\n<Points>\n";
  vector_array(out, "position", points);
  out << "</Points>\n<Lines>\n";
  scalar_array(out, "Int64", "connectivity", contacts.size(),
               [](std::size_t k) { return std::to_string(2 * k) + ' ' + std::to_string(2 * k + 1); });
  scalar_array(out, "Int64", "offsets", contacts.size(), [](std::size_t k) { return 2 * (k + 1); });
  out << "</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  check_written(out, file);
}

void PvdCollection::add(double time, int part, const std::string& relative_file) {
  entries_.push_back({time, part, relative_file});
}

void PvdCollection::write() const {
  auto out = open(file_, "pvd");
  out.precision(17);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (const auto& e : entries_)
    out << "<DataSet timestep=\"" << e.time << "\" part=\"" << e.part << "\" file=\"" << e.file << "\"/>\n";
  out << "</Collection>\n</VTKFile>\n";
  check_written(out, file_);
}

}  // namespace ff::io
