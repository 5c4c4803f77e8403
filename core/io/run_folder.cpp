#include "core/io/run_folder.hpp"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "core/io/file_write.hpp"
#include "core/io/snapshot.hpp"

namespace ff::io {

RunFolder::RunFolder(std::string dir, bool vtk, bool contacts)
    : dir_(std::move(dir)), vtk_(vtk), contacts_(contacts), pvd_(dir_ + "/vtk/run.pvd"),
      contacts_pvd_(dir_ + "/vtk/contacts.pvd") {
  std::filesystem::create_directories(dir_ + "/snapshots");
  if (vtk_ || contacts_) std::filesystem::create_directories(dir_ + "/vtk");
  const std::string file = dir_ + "/series.csv";
  write_fault("series", file);
  series_ = std::fopen(file.c_str(), "w");
  if (!series_) throw std::runtime_error("cannot write " + file);
  std::fprintf(series_,
               "time,step,kinetic_translational,kinetic_rotational,gravitational,elastic_normal,"
               "elastic_shear,elastic_rolling,vdw_potential,dissipated_normal_dashpot,"
               "dissipated_shear_dashpot,dissipated_sliding,dissipated_rolling,wall_work,balance\n");
  check_written(series_, file);
}

RunFolder::RunFolder(std::string dir, bool vtk, std::int64_t resume_step, const std::vector<std::string>& stages,
                     bool contacts)
    : dir_(std::move(dir)), vtk_(vtk), contacts_(contacts), pvd_(dir_ + "/vtk/run.pvd"),
      contacts_pvd_(dir_ + "/vtk/contacts.pvd") {
  const std::string file = dir_ + "/series.csv";
  std::vector<std::string> kept;
  {
    std::ifstream in(file);
    if (!in) throw InputError(file, "cannot read the series of the run being resumed");
    std::string line;
    while (std::getline(in, line)) {
      if (kept.empty()) { kept.push_back(line); continue; }  // the header
      const auto comma = line.find(',');
      const auto next = line.find(',', comma + 1);
      if (comma == std::string::npos || next == std::string::npos) continue;  // a torn last line
      if (std::stoll(line.substr(comma + 1, next - comma - 1)) <= resume_step) kept.push_back(line);
    }
  }
  write_fault("series", file);
  series_ = std::fopen(file.c_str(), "w");
  if (!series_) throw std::runtime_error("cannot write " + file);
  for (const auto& line : kept) std::fprintf(series_, "%s\n", line.c_str());
  check_written(series_, file);
  if (vtk_ || contacts_)
    for (const auto& stage : stages) {
      const double time = read_snapshot(dir_ + "/snapshots/" + stage + ".csv").header.at("time").get<double>();
      if (vtk_) {
        pvd_.add(time, 0, stage + ".vtp");
        pvd_.add(time, 1, stage + "_walls.vtp");
      }
      // (a stage written without its contacts, see write_stage, stays without them)
      if (contacts_ && std::filesystem::exists(dir_ + "/vtk/" + stage + "_contacts.vtp"))
        contacts_pvd_.add(time, 0, stage + "_contacts.vtp");
    }
}

RunFolder::~RunFolder() {
  if (series_) std::fclose(series_);
}

std::string RunFolder::write_stage(const World& world, std::int64_t step, const std::string& stage,
                                   const std::vector<PairContact>* contacts) {
  Snapshot s{snapshot_header(world, stage, step, "core"), snapshot_rows(world)};
  const std::string relative = "snapshots/" + stage + ".csv";
  write_snapshot(dir_ + "/" + relative, s);
  if (vtk_) {
    write_particles_vtp(dir_ + "/vtk/" + stage + ".vtp", world);
    write_walls_vtp(dir_ + "/vtk/" + stage + "_walls.vtp", world);
    pvd_.add(world.time, 0, stage + ".vtp");
    pvd_.add(world.time, 1, stage + "_walls.vtp");
    pvd_.write();
  }
  if (contacts_ && contacts) {
    write_contacts_vtp(dir_ + "/vtk/" + stage + "_contacts.vtp", *contacts);
    contacts_pvd_.add(world.time, 0, stage + "_contacts.vtp");
    contacts_pvd_.write();
  }
  return relative;
}

void RunFolder::append_series(double time, std::int64_t step, const EnergyLedger& e) {
  const std::string file = dir_ + "/series.csv";
  write_fault("series", file);
  std::fprintf(series_, "%.17g,%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
               time, static_cast<long long>(step), e.kinetic_translational,
               e.kinetic_rotational, e.gravitational, e.elastic_normal, e.elastic_shear, e.elastic_rolling,
               e.vdw_potential, e.dissipated_normal_dashpot, e.dissipated_shear_dashpot, e.dissipated_sliding,
               e.dissipated_rolling, e.wall_work, e.balance());
  check_written(series_, file);
}

}  // namespace ff::io
