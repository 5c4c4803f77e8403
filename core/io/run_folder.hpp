#pragma once
#include <cstdio>
#include <string>
#include <vector>

#include "core/io/vtk.hpp"
#include "core/world/engine_state.hpp"
#include "core/world/world.hpp"

namespace ff::io {

// The run folder every case type writes (docs/formats.md): snapshots/<stage>.csv, vtk/<stage>.vtp
// with the walls in vtk/<stage>_walls.vtp and vtk/run.pvd, series.csv (energy ledger); with
// `contacts`, the touching pairs in vtk/<stage>_contacts.vtp and vtk/contacts.pvd.
class RunFolder {
 public:
  RunFolder(std::string dir, bool vtk, bool contacts = false);
  // Reopens a run folder to resume at `step`: series rows after it are dropped (they are
  // written again) and the ParaView collections are rebuilt from the stages already written.
  RunFolder(std::string dir, bool vtk, std::int64_t resume_step, const std::vector<std::string>& stages,
            bool contacts = false);
  ~RunFolder();
  RunFolder(const RunFolder&) = delete;

  const std::string& dir() const { return dir_; }
  // Whether the stages' contacts are written (case key output.contacts).
  bool contacts() const { return contacts_; }
  // Writes the stage's snapshot (and VTK, and its contacts when given: `contacts` is ignored
  // unless contacts()); returns the snapshot path relative to dir.
  std::string write_stage(const World& world, std::int64_t step, const std::string& stage,
                          const std::vector<PairContact>* contacts = nullptr);
  void append_series(double time, std::int64_t step, const EnergyLedger& energy);

 private:
  std::string dir_;
  bool vtk_, contacts_;
  PvdCollection pvd_, contacts_pvd_;
  std::FILE* series_ = nullptr;
};

}  // namespace ff::io
