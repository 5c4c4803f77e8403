#pragma once
#include <cstdio>
#include <string>
#include <vector>

#include "core/io/vtk.hpp"
#include "core/world/engine_state.hpp"
#include "core/world/world.hpp"

namespace ff::io {

// The run folder every case type writes (docs/formats.md): snapshots/<stage>.csv, vtk/<stage>.vtp
// with the walls in vtk/<stage>_walls.vtp and vtk/run.pvd, series.csv (energy ledger).
class RunFolder {
 public:
  RunFolder(std::string dir, bool vtk);
  // Reopens a run folder to resume at `step`: series rows after it are dropped (they are
  // written again) and the ParaView collection is rebuilt from the stages already written.
  RunFolder(std::string dir, bool vtk, std::int64_t resume_step, const std::vector<std::string>& stages);
  ~RunFolder();
  RunFolder(const RunFolder&) = delete;

  const std::string& dir() const { return dir_; }
  // Writes the stage's snapshot (and VTK); returns the snapshot path relative to dir.
  std::string write_stage(const World& world, std::int64_t step, const std::string& stage);
  void append_series(double time, std::int64_t step, const EnergyLedger& energy);

 private:
  std::string dir_;
  bool vtk_;
  PvdCollection pvd_;
  std::FILE* series_ = nullptr;
};

}  // namespace ff::io
