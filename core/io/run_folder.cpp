#include "core/io/run_folder.hpp"

#include <filesystem>
#include <stdexcept>

#include "core/io/snapshot.hpp"

namespace ff::io {

RunFolder::RunFolder(std::string dir, bool vtk) : dir_(std::move(dir)), vtk_(vtk), pvd_(dir_ + "/vtk/run.pvd") {
  std::filesystem::create_directories(dir_ + "/snapshots");
  if (vtk_) std::filesystem::create_directories(dir_ + "/vtk");
  series_ = std::fopen((dir_ + "/series.csv").c_str(), "w");
  if (!series_) throw std::runtime_error("cannot write " + dir_ + "/series.csv");
  std::fprintf(series_,
               "time,step,kinetic_translational,kinetic_rotational,gravitational,elastic_normal,"
               "elastic_shear,elastic_rolling,vdw_potential,dissipated_normal_dashpot,"
               "dissipated_shear_dashpot,dissipated_sliding,dissipated_rolling,wall_work,balance\n");
}

RunFolder::~RunFolder() {
  if (series_) std::fclose(series_);
}

std::string RunFolder::write_stage(const Engine& engine, const std::string& stage) {
  const World& world = engine.world();
  Snapshot s{snapshot_header(world, stage, engine.steps(), "core"), snapshot_rows(world)};
  const std::string relative = "snapshots/" + stage + ".csv";
  write_snapshot(dir_ + "/" + relative, s);
  if (vtk_) {
    write_particles_vtp(dir_ + "/vtk/" + stage + ".vtp", world);
    write_walls_vtp(dir_ + "/vtk/" + stage + "_walls.vtp", world);
    pvd_.add(world.time, 0, stage + ".vtp");
    pvd_.add(world.time, 1, stage + "_walls.vtp");
    pvd_.write();
  }
  return relative;
}

void RunFolder::append_series(const Engine& engine) {
  const EnergyLedger e = engine.energy();
  std::fprintf(series_, "%.17g,%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
               engine.time(), static_cast<long long>(engine.steps()), e.kinetic_translational,
               e.kinetic_rotational, e.gravitational, e.elastic_normal, e.elastic_shear, e.elastic_rolling,
               e.vdw_potential, e.dissipated_normal_dashpot, e.dissipated_shear_dashpot, e.dissipated_sliding,
               e.dissipated_rolling, e.wall_work, e.balance());
  std::fflush(series_);
}

}  // namespace ff::io
