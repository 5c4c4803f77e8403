#pragma once
// The step kernel's data, internal to core/engine: the public engine.hpp names only PassState,
// so a change here recompiles the engine alone, not its users.
#include <array>
#include <cstdint>
#include <vector>

#include "core/engine/block_schedule.hpp"
#include "core/engine/engine.hpp"
#include "core/model/contact_model.hpp"
#include "core/world/engine_state.hpp"

namespace ff {

// What a pair is at the last pass. The pass skips what the kind says is zero instead of reading
// it: an apart pair's load and history, a vdW-only pair's history and torque.
enum class PairKind : std::uint8_t {
  apart = 0,     // beyond the vdW range (or not touching, without adhesion)
  vdw_only = 1,  // within the vdW range, not touching: a central force, no springs
  touching = 2,
};
// The segments of a block's pass order, first to last.
inline constexpr PairKind kSegmentOrder[3] = {PairKind::touching, PairKind::vdw_only, PairKind::apart};

// What a pair is at squared distance dist2 (reach2: the square of contact plus the vdW range).
// Without adhesion a pair that does not touch is apart, as the one-contact law has it, even just
// inside contact^2 (reach2 then), where the root is the contact distance itself and the gap
// zero. The one rule of the rebuild's sort and of the pass's one-by-one classification.
FF_INLINE PairKind pair_kind(double dist2, double contact, double reach2, bool adhesion) {
  if (dist2 > reach2) return PairKind::apart;
  return touches(dist2, contact) ? PairKind::touching : adhesion ? PairKind::vdw_only : PairKind::apart;
}

// Componentwise: a squared norm underflows to zero for springs of ~1e-160 N and below, which
// would drop them at a rebuild (and make a resumed run differ from the uninterrupted one).
FF_INLINE bool has_history(const model::ContactHistory& h) {
  return (h.shear.array() != 0.0).any() || (h.rolling.array() != 0.0).any();
}

// A pair in the pass order: its index in the list, its row particle, its partner and the
// partner's image code.
struct PassPair {
  int pair, row, partner, image;
};

// A block's pairs in the pass order: [begin, touching_end) touching, then vdW-only to vdw_end,
// then apart to end. Sorted by kind at the rebuild and kept exact by the pass, which moves each
// pair whose kind changed to its kind's segment; the first two segments are evaluated four at a
// time without a classification of their own.
struct BlockSegments {
  int begin, touching_end, vdw_end, end;
  // The kind of the segment that position k lies in.
  PairKind kind_at(int k) const {
    return k < touching_end ? PairKind::touching : k < vdw_end ? PairKind::vdw_only : PairKind::apart;
  }
};

// What the pair pass reads and keeps of every pair, one column per quantity, so a group of four
// consecutive slots loads each quantity in one vector load. `Column` is std::vector for the
// engine's own columns (PassSlots, PassState::slots) and a raw pointer for the pass's view of
// them (SlotView).
// Set at the rebuild: the contact distance Ra + Rb; the square of the reach (contact plus the
// vdW range, or contact alone without adhesion); Req, kn and eta_n; the column slot of the
// pair's partner load; the mixed material's index (species x species). Kept by the pass: the
// contact history, componentwise (oriented as model::ContactHistory), and the kind.
template <template <class> class Column>
struct SlotColumns {
  Column<double> contact, reach2, req, kn, eta_n;
  std::array<Column<double>, 3> shear, rolling;
  Column<int> column;
  Column<std::uint16_t> mix;
  Column<PairKind> kind;

  FF_INLINE model::ContactHistory history(int k) const {
    return {Vec3(shear[0][k], shear[1][k], shear[2][k]), Vec3(rolling[0][k], rolling[1][k], rolling[2][k])};
  }
  // A touching contact that ends releases its springs.
  // (The raw-pointer view's.)
  FF_INLINE void clear_history(int k) const {
    for (int c = 0; c < 3; ++c) shear[c][k] = rolling[c][k] = 0.0;
  }
};

// f(a.column, b.column, ...) for every column of the slot sets given, in one list: resize, the
// pass's view, the rebuild's fill and the moves' swap all go through it, so a column added to
// SlotColumns cannot be left out of one of them.
template <class F, class... Slots> FF_INLINE void for_each_column(F&& f, Slots&... s) {
  f(s.contact...);
  f(s.reach2...);
  f(s.req...);
  f(s.kn...);
  f(s.eta_n...);
  for (int c = 0; c < 3; ++c) f(s.shear[c]...);
  for (int c = 0; c < 3; ++c) f(s.rolling[c]...);
  f(s.column...);
  f(s.mix...);
  f(s.kind...);
}

template <class T> using ColumnVector = std::vector<T>;
template <class T> using ColumnPointer = T*;
using SlotView = SlotColumns<ColumnPointer>;

struct PassSlots : SlotColumns<ColumnVector> {
  // `slots` zeroed slots (kind apart), with a group's worth of padding past the end.
  void resize(std::size_t slots);
  // Raw pointers to the columns: kept in registers in the pass instead of reloading each
  // vector's data pointer after every store.
  SlotView view();
};

// What a pair does to its partner, stored at the pair's column slot, so the gather pass reads a
// particle's loads in one run (the row particle's share is summed in the pair pass).
struct PartnerLoad {
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
};

// A pair classified one by one and queued for the lanes: its slot, row particle and partner,
// the vector from the row particle to the partner and its square (one record, so the
// classification keeps one pointer per queue in a register).
struct QueuedPair {
  int slot, row, partner;
  double dist2, dx, dy, dz;
};

// One thread's scratch space in the pair pass, reused block after block: the pass positions
// deferred to the one-by-one classification, and the pairs it queues by kind for the lanes.
// Sized for the largest block.
struct PairScratch {
  std::vector<int> deferred;
  std::vector<QueuedPair> touching_queue, vdw_queue;
  void reserve(std::size_t pairs);
};

// What one thread counts over the engine's life.
struct ThreadCounts {
  std::int64_t moves = 0;       // pairs moved to another segment of the pass order
  std::int64_t taken_over = 0;  // blocks run from another thread's share (the team's Claims)
};

// The engine's kernel state beside the World and the neighbour list: the pass order with its
// slots, the partner loads and row sums, the wall contacts' history, the threads' scratch and
// counts, the block schedule.
struct PassState {
  std::vector<PassPair> pass_pairs;
  std::vector<BlockSegments> block_segments;
  PassSlots slots;
  std::vector<PartnerLoad> partner_load;  // by column slot
  std::vector<Vec3> row_force, row_torque;
  // each wall candidate's contact history (candidate s of NeighbourList::wall_index)
  std::vector<model::ContactHistory> wall_history;
  std::vector<PairScratch> scratch;   // one per thread
  std::vector<ThreadCounts> counts;   // one per thread
  BlockSchedule schedule;
  std::size_t block_pairs = 0;  // most pairs in one block
  std::vector<EnergyTally> block_tally;  // per block: the pair pass's, then the gather's
  std::vector<double> block_d2;          // per block: the drift's largest squared displacement
};

}  // namespace ff
