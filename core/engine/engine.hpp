#pragma once
#include <cmath>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/model/calibration.hpp"
#include "core/model/contact_model.hpp"
#include "core/search/neighbour_list.hpp"
#include "core/world/engine_state.hpp"
#include "core/world/world.hpp"

namespace ff {

struct PassState;

struct EngineOptions {
  double dt = 0.0;                 // the timestep, s (> 0)
  bool force_timestep = false;     // allow dt above the stability bound
  double skin = 0.0;               // Verlet skin, m; 0 = default (0.25 x smallest radius)
  bool track_energy = true;        // integrate dissipation and wall work every step
  bool sort_particles = true;      // reorder along a space-filling curve at each rebuild
  double overlap_tolerance = 0.01; // allowed initial overlap, fraction of the smaller radius
  bool time_passes = false;        // accumulate the wall time of each pass (benchmarks)
};

// Wall seconds spent in each pass of the step since the engine started (EngineOptions::time_passes).
// The pair and gather passes include the wait of the faster thread for the slower.
struct PassSeconds {
  double drift = 0.0;    // half kick and drift, displacement check
  double rebuild = 0.0;  // sort, neighbour search, history carried over
  double pairs = 0.0;    // pair pass
  double gather = 0.0;   // gather pass: partner loads, walls, closing half kick
};

// An initial overlap beyond EngineOptions::overlap_tolerance: particle `a` (by id) overlaps
// particle `b` (by id), or wall index `wall` when b < 0. Lets a caller name its own input.
struct OverlapError : std::invalid_argument {
  OverlapError(const std::string& what, std::int64_t a, std::int64_t b, int wall, double overlap)
      : std::invalid_argument(what), a(a), b(b), wall(wall), overlap(overlap) {}
  std::int64_t a, b;
  int wall;
  double overlap;  // m
};

// Radius range of each species present, for the timestep bound.
std::vector<model::SpeciesRange> species_ranges(const World& world);
model::TimestepBound timestep_bound(const World& world, const model::Laws& laws);
// Why `dt` may not run under `bound` ("" when it may: at or below the bound, or `forced`). The
// one check and message of the engine, the case runners and `fineflow case`.
// Whether two spheres whose centres are sqrt(dist2) apart overlap, with contact distance
// `contact` = Ra + Rb: exactly `contact - sqrt(dist2) > 0`, the test of the force laws, but
// decided from the square alone outside a band of relative width 1e-14 about contact^2, where
// the rounded root cannot fall on the other side of `contact`, so the root is not on the
// classification's critical path (the lanes take it four at a time).
inline constexpr double kTouchBand = 1e-14;
// Outside the band: a bool for one pair, a lane mask for four (the pair pass's segments).
template <class R> FF_INLINE auto surely_touching(R dist2, R contact) {
  return dist2 < (contact * contact) * (1.0 - kTouchBand);
}
template <class R> FF_INLINE auto surely_not_touching(R dist2, R contact) {
  return dist2 > (contact * contact) * (1.0 + kTouchBand);
}
FF_INLINE bool touches(double dist2, double contact) {
  if (surely_touching(dist2, contact)) return true;
  if (surely_not_touching(dist2, contact)) return false;
  return contact - std::sqrt(dist2) > 0.0;
}

std::string timestep_refusal(double dt, const model::TimestepBound& bound, bool forced);

// The step: forces over the Verlet list, velocity Verlet for translation and rotation, the
// energy ledger. Deterministic at any thread count: each pair's force is computed once into its
// own slot and every particle sums its slots in a fixed order.
class Engine {
 public:
  Engine(World world, model::Laws laws, EngineOptions options);
  // Continues from a checkpoint: the World's forces are taken as they are (no priming) and no
  // overlap check is made (a settled pile is legitimately overlapped).
  Engine(World world, model::Laws laws, EngineOptions options, const EngineCheckpoint& resume);
  Engine(Engine&&) noexcept;
  Engine& operator=(Engine&&) noexcept;
  ~Engine();

  void step();
  void run(std::int64_t steps);

  const World& world() const { return world_; }
  World& world() { return world_; }  // walls may be changed between steps (cases)
  double time() const { return world_.time; }
  double dt() const { return options_.dt; }
  std::int64_t steps() const { return steps_; }
  std::int64_t rebuilds() const { return rebuilds_; }
  const model::Laws& laws() const { return laws_; }
  const model::TimestepBound& bound() const { return bound_; }
  const NeighbourList& neighbours() const { return list_; }
  // Each pair's contact history now, in list order (pair q of neighbours()).
  std::vector<model::ContactHistory> pair_histories() const;
  // Each wall contact's history now, by wall candidate (candidate s of neighbours().wall_index).
  const std::vector<model::ContactHistory>& wall_histories() const;

  // The touching pairs at the last force evaluation, in list order, each with the force the
  // pair pass applied (the partner load it stored; the row particle got its opposite). Read on
  // demand from the kernel's state: the step does no work for it. Wall contacts are not listed:
  // the gather pass adds their force to the particle's without keeping it. Throws
  // std::logic_error when no force evaluation has been made since a resume (forces_current()).
  std::vector<PairContact> touching_contacts() const;
  // False between a resume from a checkpoint and its first step: the pairs' loads are not
  // restored (the World's forces are), so touching_contacts() has nothing to report yet.
  bool forces_current() const { return forces_current_; }
  // Index of a particle by its stable id (the engine reorders particles).
  int index_of(std::int64_t id) const;
  // Stored energies now plus the accumulated dissipation and wall work.
  EnergyLedger energy() const;
  // Call after changing walls (activation, motion) so the wall candidate lists are rebuilt.
  void walls_changed() { rebuild_pending_ = true; }
  // True when the last step rebuilt the neighbour list: the moments a checkpoint is exact.
  bool rebuilt_last_step() const { return last_rebuild_step_ == steps_; }
  // How many times a pair has moved from one segment of its block's pass order to the next
  // between rebuilds (the same at any thread count).
  std::int64_t pass_order_moves() const;
  // Blocks of the pair and gather passes that a thread ran from another thread's share since the
  // engine started (the block schedule's claims): the work one thread took over from a slower one.
  std::int64_t blocks_taken_over() const;
  // The threads the passes run on: threads_set() where it is set, else the pick for this
  // world's particle count (threads_for_particles, core/threads/team.hpp). A pass may run on
  // fewer: on the caller alone while another thread's core is taken (Team).
  int threads_wanted() const;
  // Pairs whose kind at the last pass is not that of the pass-order segment they are in: zero
  // after every step, since the moves keep the segments exact (a check for tests; walks every
  // pair).
  std::int64_t pairs_outside_their_segment() const;
  EngineCheckpoint checkpoint() const;
  const PassSeconds& pass_seconds() const { return pass_seconds_; }

 private:
  // Forces at the current positions; springs advance by history_dt (0 when only priming the
  // forces), then velocities get the closing half kick `kick` (0 when priming). kC: the clipped
  // normal law of profile yade_viscel.
  template <bool kN, bool kT, bool kR, bool kA, bool kE, bool kC>
  void compute_forces(double history_dt, double kick);
  void forces(double history_dt, double kick);
  void setup();
  void check_initial_overlaps() const;
  void rebuild();
  using HistoryMap = std::unordered_map<std::uint64_t, model::ContactHistory>;
  void collect_history(HistoryMap& pair_history, HistoryMap& wall_history) const;
  void rebuild_with(const HistoryMap& pair_history, const HistoryMap& wall_history);
  double max_wall_displacement() const;

  World world_;
  model::Laws laws_;
  EngineOptions options_;
  model::TimestepBound bound_;
  NeighbourList list_;
  std::vector<model::MixedMaterial> pair_mix_;  // species x species
  std::vector<model::MixedMaterial> wall_mix_;  // species x wall material
  int species_count_ = 0;
  // the kernel's state: the pass order and its slots, loads, wall history, threads' scratch
  // (core/engine/pass_state.hpp, internal to the engine)
  std::unique_ptr<PassState> state_;
  void prepare_threads();
  std::vector<Vec3> reference_x_;
  std::vector<Vec3> reference_wall_shift_;
  EnergyTally tally_;
  std::int64_t steps_ = 0, rebuilds_ = 0, last_rebuild_step_ = -1;
  bool rebuild_pending_ = false;
  bool forces_current_ = false;  // the partner loads are this state's (forces_current)
  double max_displacement_ = 0.0;
  PassSeconds pass_seconds_;
};

}  // namespace ff
