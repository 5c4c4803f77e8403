#include "core/engine/engine.hpp"

#include "core/engine/block_schedule.hpp"
#include "core/engine/gather_pass.hpp"
#include "core/engine/pair_pass.hpp"
#include "core/engine/pass_state.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "core/threads/team.hpp"

namespace ff {

namespace {

constexpr int kSlabsPerCell = 2;  // slabs of the particle order per search cell (rebuild_with)

std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

std::uint64_t morton(const std::array<int, 3>& c) {
  return spread_bits(std::uint64_t(c[0])) | spread_bits(std::uint64_t(c[1])) << 1 |
         spread_bits(std::uint64_t(c[2])) << 2;
}

// The axis along which the particle order runs slab by slab: the most cells, a periodic axis's
// counting half (ties: the first axis).
int thread_cut_axis(const CellGrid& grid) {
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (grid.cells[k] * (grid.periodic[axis] ? 2 : 1) > grid.cells[axis] * (grid.periodic[k] ? 2 : 1)) axis = k;
  return axis;
}

// `count` pass records from `from` into `to` in the segments' order (touching, vdW-only, apart,
// by `kind_of`), each kind in the order it had; returns where the vdW-only and the apart ones
// begin. The rebuild's ordering.
template <class PassRecord, class KindOf>
FF_INLINE std::pair<int, int> sort_by_kind(const PassRecord* from, int count, PassRecord* to, KindOf kind_of) {
  int k = 0, begins[3] = {0, 0, 0};
  for (int segment = 0; segment < 3; ++segment) {
    begins[segment] = k;
    for (int e = 0; e < count; ++e)
      if (kind_of(from[e]) == kSegmentOrder[segment]) to[k++] = from[e];
  }
  return {begins[1], begins[2]};
}

std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  if (a > b) std::swap(a, b);
  return std::uint64_t(a) << 32 | std::uint64_t(b);
}

// A pair's history is oriented: the shear spring is the force on the partner (b), the rolling
// moment the one on the row particle (a). The list stores a pair under its lower index, which a
// re-sort can change, so across a rebuild the history is kept in the orientation from the
// smaller id to the larger and flipped back if the new list holds the pair the other way round.
model::ContactHistory oriented_by_id(model::ContactHistory h, std::int64_t id_a, std::int64_t id_b) {
  if (id_a > id_b) {
    h.shear = -h.shear;
    h.rolling = -h.rolling;
  }
  return h;
}

std::string format_bound(const model::TimestepBound& b) {
  std::ostringstream s;
  for (const auto& m : b.modes) s << "\n  " << m.mode << ": dt_c = " << m.dt_critical << " s (" << m.where << ")";
  return s.str();
}

}  // namespace

std::string timestep_refusal(double dt, const model::TimestepBound& bound, bool forced) {
  if (forced || !(dt > bound.dt_critical)) return "";
  std::ostringstream s;
  s << "dt = " << dt << " s is above the stability bound dt_c = " << bound.dt_critical << " s ("
    << bound.controlling << "); lower it, or set timestep.force = true to run anyway. Bound per mode:"
    << format_bound(bound);
  return s.str();
}

std::vector<model::SpeciesRange> species_ranges(const World& world) {
  std::vector<model::SpeciesRange> ranges;
  const Particles& p = world.particles;
  for (int s = 0; s < int(world.species.size()); ++s) {
    double lo = INFINITY, hi = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.species[i] == s) {
        lo = std::min(lo, p.radius[i]);
        hi = std::max(hi, p.radius[i]);
      }
    if (hi > 0.0) ranges.push_back({world.species[s].name, world.species[s], lo, hi});
  }
  return ranges;
}

model::TimestepBound timestep_bound(const World& world, const model::Laws& laws) {
  std::vector<model::Material> walls;
  for (const Wall& w : world.walls) {
    model::Material m = world.wall_materials.at(w.material);
    if (!w.adhesion) m.hamaker = 0.0;  // no vdW mode against this wall
    walls.push_back(m);
  }
  return model::timestep_bound(laws, species_ranges(world), walls);
}

Engine::Engine(World world, model::Laws laws, EngineOptions options)
    : world_(std::move(world)), laws_(laws), options_(options), state_(std::make_unique<PassState>()) {
  setup();
  rebuild();
  check_initial_overlaps();
  forces(0.0, 0.0);
}

Engine::Engine(World world, model::Laws laws, EngineOptions options, const EngineCheckpoint& resume)
    : world_(std::move(world)), laws_(laws), options_(options), state_(std::make_unique<PassState>()) {
  setup();
  HistoryMap pairs(resume.pair_history.begin(), resume.pair_history.end());
  HistoryMap walls(resume.wall_history.begin(), resume.wall_history.end());
  rebuild_with(pairs, walls);
  tally_ = resume.tally;
  steps_ = resume.steps;
  rebuilds_ = resume.rebuilds;
  last_rebuild_step_ = steps_;
}

Engine::Engine(Engine&&) noexcept = default;
Engine& Engine::operator=(Engine&&) noexcept = default;
Engine::~Engine() = default;

EngineCheckpoint Engine::checkpoint() const {
  HistoryMap pairs, walls;
  collect_history(pairs, walls);
  EngineCheckpoint c;
  c.pair_history.assign(pairs.begin(), pairs.end());
  c.wall_history.assign(walls.begin(), walls.end());
  // a fixed order, so equal states give equal files
  std::sort(c.pair_history.begin(), c.pair_history.end(), [](auto& a, auto& b) { return a.first < b.first; });
  std::sort(c.wall_history.begin(), c.wall_history.end(), [](auto& a, auto& b) { return a.first < b.first; });
  c.tally = tally_;
  c.steps = steps_;
  c.rebuilds = rebuilds_;
  return c;
}

void Engine::setup() {
  Particles& p = world_.particles;
  species_count_ = int(world_.species.size());
  if (const char* law = model::viscel_conflict(laws_))
    throw std::invalid_argument(std::string("model.") + law + ": " + model::kViscelRule);
  if (species_count_ == 0) throw std::invalid_argument("species: at least one species is required");
  if (species_count_ > 255)  // the slots hold species x species in 16 bits
    throw std::invalid_argument("species: at most 255 species are supported, got " + std::to_string(species_count_));
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.species[i] < 0 || p.species[i] >= species_count_)
      throw std::invalid_argument("particle " + std::to_string(p.id[i]) + ": species index out of range");
    if (!(p.radius[i] > 0.0))
      throw std::invalid_argument("particle " + std::to_string(p.id[i]) + ": radius must be > 0");
  }
  for (const Wall& w : world_.walls)
    if (w.material < 0 || w.material >= int(world_.wall_materials.size()))
      throw std::invalid_argument("wall " + w.name + ": material index out of range");

  for (const auto& a : world_.species)
    for (const auto& b : world_.species) pair_mix_.push_back(model::mix(a, b, laws_.profile));
  for (const auto& a : world_.species)
    for (const auto& w : world_.wall_materials) wall_mix_.push_back(model::mix(a, w, laws_.profile));

  if (options_.skin <= 0.0) {
    double r_min = INFINITY;
    for (double r : p.radius) r_min = std::min(r_min, r);
    options_.skin = std::isfinite(r_min) ? 0.25 * r_min : 1e-6;
  }
  if (p.size() > 0) {
    bound_ = ff::timestep_bound(world_, laws_);
    if (!(options_.dt > 0.0)) throw std::invalid_argument("timestep: dt must be > 0");
    const std::string refusal = timestep_refusal(options_.dt, bound_, options_.force_timestep);
    if (!refusal.empty()) throw std::invalid_argument("timestep: " + refusal);
  }
}

// Refuse an input whose particles start deeply overlapped: it would explode on step one.
void Engine::check_initial_overlaps() const {
  const Particles& p = world_.particles;
  const double tol = options_.overlap_tolerance;
  for (int i = 0; i < int(p.size()); ++i) {
    for (int q = list_.row_begin[i]; q < list_.row_begin[i + 1]; ++q) {
      const int j = list_.partner[q];
      const double d = (p.x[j] + list_.shift(q) - p.x[i]).norm();
      const double overlap = p.radius[i] + p.radius[j] - d;
      if (overlap > tol * std::min(p.radius[i], p.radius[j])) {
        std::ostringstream s;
        s << "particles: " << p.id[i] << " and " << p.id[j] << " overlap by " << overlap
          << " m, more than the tolerance " << tol << " x the smaller radius";
        throw OverlapError(s.str(), p.id[i], p.id[j], -1, overlap);
      }
    }
    for (int s = list_.wall_begin[i]; s < list_.wall_begin[i + 1]; ++s) {
      const Wall& w = world_.walls[list_.wall_index[s]];
      Vec3 n;
      double dist = 0.0;
      if (w.surface_distance(p.x[i], world_.time, n, dist) &&
          p.radius[i] - dist > tol * p.radius[i]) {
        std::ostringstream m;
        m << "particles: " << p.id[i] << " overlaps wall '" << w.name << "' by "
          << p.radius[i] - dist << " m, more than the tolerance " << tol << " x its radius";
        throw OverlapError(m.str(), p.id[i], -1, list_.wall_index[s], p.radius[i] - dist);
      }
    }
  }
}

int Engine::index_of(std::int64_t id) const {
  const auto& ids = world_.particles.id;
  const auto it = std::find(ids.begin(), ids.end(), id);
  if (it == ids.end()) throw std::out_of_range("no particle with id " + std::to_string(id));
  return int(it - ids.begin());
}

double Engine::max_wall_displacement() const {
  double d = 0.0;
  for (std::size_t w = 0; w < world_.walls.size(); ++w)
    d = std::max(d, (world_.walls[w].motion.displacement(world_.time) - reference_wall_shift_[w]).norm());
  return d;
}

void Engine::rebuild() {
  HistoryMap pair_history, wall_history;
  collect_history(pair_history, wall_history);
  rebuild_with(pair_history, wall_history);
}

void Engine::collect_history(HistoryMap& pair_history, HistoryMap& wall_history) const {
  const Particles& p = world_.particles;
  const PassState& s = *state_;
  for (int k = 0; k < int(s.pass_pairs.size()); ++k) {
    const model::ContactHistory h = s.slots.history(k);
    if (has_history(h)) {
      const std::int64_t a = p.id[s.pass_pairs[k].row], b = p.id[s.pass_pairs[k].partner];
      pair_history[pair_key(a, b)] = oriented_by_id(h, a, b);
    }
  }
  for (int i = 0; i < int(list_.row_begin.size()) - 1; ++i) {
    for (int c = list_.wall_begin[i]; c < list_.wall_begin[i + 1]; ++c)
      if (has_history(s.wall_history[c]))
        wall_history[std::uint64_t(p.id[i]) << 16 | std::uint64_t(list_.wall_index[c])] = s.wall_history[c];
  }
}

std::vector<model::ContactHistory> Engine::pair_histories() const {
  const PassState& s = *state_;
  std::vector<model::ContactHistory> h(s.pass_pairs.size());
  for (int k = 0; k < int(s.pass_pairs.size()); ++k) h[s.pass_pairs[k].pair] = s.slots.history(k);
  return h;
}

std::vector<PairContact> Engine::touching_contacts() const {
  if (!forces_current_)
    throw std::logic_error("Engine::touching_contacts: no force evaluation since the engine was resumed");
  const PassState& s = *state_;
  const Particles& p = world_.particles;
  // pass positions of the touching pairs, by list index (list order does not depend on the
  // pass order's moves)
  std::vector<int> position_of(s.pass_pairs.size(), -1);
  for (int k = 0; k < int(s.pass_pairs.size()); ++k)
    if (s.slots.kind[k] == PairKind::touching) position_of[s.pass_pairs[k].pair] = k;
  std::vector<PairContact> out;
  for (int q = 0; q < int(position_of.size()); ++q) {
    const int k = position_of[q];
    if (k < 0) continue;
    const PassPair& pp = s.pass_pairs[k];
    const int i = pp.row, j = pp.partner;
    PairContact c;
    c.id_a = p.id[i];
    c.id_b = p.id[j];
    const Vec3 d = p.x[j] + list_.shift(q) - p.x[i];
    const double dist = d.norm();
    c.a = world_.box.wrap(p.x[i]);
    c.b = c.a + d;
    c.normal = d * (1.0 / dist);  // as the pair pass forms it
    c.force_on_b = s.partner_load[s.slots.column[k]].force;
    c.normal_force = c.force_on_b.dot(c.normal);
    c.overlap = s.slots.contact[k] - dist;
    out.push_back(c);
  }
  return out;
}

const std::vector<model::ContactHistory>& Engine::wall_histories() const { return state_->wall_history; }

void PassSlots::resize(std::size_t slots) {
  const std::size_t padded = slots + kLanes;
  for_each_column([&](auto& column) { column.assign(padded, {}); }, *this);
}

SlotView PassSlots::view() {
  SlotView v;
  for_each_column([](auto& column, auto& pointer) { pointer = column.data(); }, *this, v);
  return v;
}

void Engine::rebuild_with(const HistoryMap& pair_history, const HistoryMap& wall_history) {
  Particles& p = world_.particles;
  for (auto& x : p.x) x = world_.box.wrap(x);
  if (options_.sort_particles && p.size() > 1) {
    const CellGrid grid(p, world_.box, max_pair_cutoff(p, laws_, options_.skin));
    // Slabs half a cell thick across the axis whose cuts meet the fewest pairs (the longest, a
    // periodic one counting half: its cut is met twice), each slab in Morton order of the
    // cells. The threads' runs then meet at about a plane, which far fewer pairs cross than the
    // boundary of a run of the Morton curve (docs/perf-log.md).
    const int slab_axis = thread_cut_axis(grid);
    std::vector<std::pair<int, std::uint64_t>> code(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::array<int, 3> c = grid.coordinates(p.x[i]);
      const double along = (p.x[i][slab_axis] - grid.origin[slab_axis]) / grid.cell_length[slab_axis];
      code[i] = {std::clamp(int(std::floor(kSlabsPerCell * along)), 0, kSlabsPerCell * grid.cells[slab_axis] - 1), morton(c)};
    }
    std::vector<int> order(p.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return code[a] < code[b]; });
    p.permute(order);
  }

  list_.build(p, world_.box, world_.walls, world_.time, laws_, options_.skin, threads_wanted());
  PassState& s = *state_;
  const std::size_t pairs = list_.pair_count();
  s.pass_pairs.resize(pairs);
  s.wall_history.assign(list_.wall_index.size(), model::ContactHistory{});
  // the slots in list order, until the pass order is known
  PassSlots by_pair;
  by_pair.resize(pairs);
  std::vector<PairKind> kind_at_rebuild(pairs);
  const int n = int(p.size());
  // Every row writes only its own pairs (and the maps are only read), so rows run in parallel.
  Team& team = Team::shared();
  const int threads = threads_wanted();
  team.run(n > 256 ? threads : 1, block_count(n), nullptr, [&](Claims& claims) {
   for (int b; (b = claims.next()) >= 0; claims.done())
    for (int i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
    for (int q = list_.row_begin[i]; q < list_.row_begin[i + 1]; ++q) {
      const int j = list_.partner[q];
      model::ContactHistory h;
      if (!pair_history.empty()) {
        const auto it = pair_history.find(pair_key(p.id[i], p.id[j]));
        if (it != pair_history.end()) h = oriented_by_id(it->second, p.id[i], p.id[j]);
      }
      const int mix = p.species[i] * species_count_ + p.species[j];
      const model::PairConstants k =
          model::pair_constants(pair_mix_[mix], p.radius[i], p.radius[j], p.mass[i], p.mass[j]);
      const double contact = p.radius[i] + p.radius[j];
      const double reach = contact + model::interaction_range(laws_, k.req);
      by_pair.contact[q] = contact;
      by_pair.reach2[q] = reach * reach;
      by_pair.req[q] = k.req;
      by_pair.kn[q] = k.kn;
      by_pair.eta_n[q] = k.eta_n;
      for (int c = 0; c < 3; ++c) {
        by_pair.shear[c][q] = h.shear[c];
        by_pair.rolling[c][q] = h.rolling[c];
      }
      by_pair.column[q] = list_.pair_column[q];
      by_pair.mix[q] = std::uint16_t(mix);
      by_pair.kind[q] = has_history(h) ? PairKind::touching : PairKind::apart;  // loads start at zero
      s.pass_pairs[q] = {q, i, j, list_.image[q]};
      const double dist2 = (p.x[j] + list_.shift(q) - p.x[i]).squaredNorm();
      kind_at_rebuild[q] = pair_kind(dist2, contact, by_pair.reach2[q], laws_.adhesion);
    }
    if (!wall_history.empty())
      for (int c = list_.wall_begin[i]; c < list_.wall_begin[i + 1]; ++c) {
        const auto it = wall_history.find(std::uint64_t(p.id[i]) << 16 | std::uint64_t(list_.wall_index[c]));
        if (it != wall_history.end()) s.wall_history[c] = it->second;
      }
    }
  });

  s.partner_load.assign(pairs, PartnerLoad{});
  const int blocks = block_count(n);
  // Each block's pass order: its pairs by what they are now (touching, vdW-only, apart), each
  // kind in list order.
  s.block_segments.resize(blocks);
  {
    const std::vector<PassPair> in_list_order = s.pass_pairs;
    team.run(blocks > 4 ? threads : 1, blocks, nullptr, [&](Claims& claims) {
      for (int b; (b = claims.next()) >= 0; claims.done()) {
        const int first = list_.row_begin[b * kBlock], last = list_.row_begin[std::min(n, (b + 1) * kBlock)];
        const auto [vdw_begin, apart_begin] = sort_by_kind(
            in_list_order.data() + first, last - first, s.pass_pairs.data() + first,
            [&](const PassPair& pair) { return kind_at_rebuild[pair.pair]; });
        s.block_segments[b] = {first, first + vdw_begin, first + apart_begin, last};
      }
    });
  }
  s.slots.resize(pairs);
  constexpr int kSlotChunk = 4096;
  const int chunks = int((pairs + kSlotChunk - 1) / kSlotChunk);
  team.run(chunks > 1 ? threads : 1, chunks, nullptr, [&](Claims& claims) {
    for (int c; (c = claims.next()) >= 0; claims.done())
      for (int k = c * kSlotChunk; k < std::min(int(pairs), (c + 1) * kSlotChunk); ++k) {
        const int q = s.pass_pairs[k].pair;
        for_each_column([&](auto& to, const auto& from) { to[k] = from[q]; }, s.slots, by_pair);
      }
  });
  std::vector<double> rows_plus_pairs(blocks);
  s.block_pairs = 0;
  for (int b = 0; b < blocks; ++b) {
    const int end = std::min(n, (b + 1) * kBlock);
    const int block_pair_count = list_.row_begin[end] - list_.row_begin[b * kBlock];
    s.block_pairs = std::max<std::size_t>(s.block_pairs, block_pair_count);
    rows_plus_pairs[b] = block_pair_count + end - b * kBlock;
  }
  s.schedule.set_counts(rows_plus_pairs);
  prepare_threads();
  s.row_force.assign(p.size(), Vec3::Zero());
  s.row_torque.assign(p.size(), Vec3::Zero());
  reference_x_ = p.x;
  reference_wall_shift_.clear();
  for (const Wall& w : world_.walls) reference_wall_shift_.push_back(w.motion.displacement(world_.time));
  rebuild_pending_ = false;
  ++rebuilds_;
  last_rebuild_step_ = steps_;
}

int Engine::threads_wanted() const {
  const int set = threads_set();
  return set > 0 ? set : threads_for_particles(int(world_.particles.size()));
}

// Scratch and counts for every thread the next parallel region can have (the count may change
// between steps).
void Engine::prepare_threads() {
  PassState& s = *state_;
  const std::size_t threads = std::max<std::size_t>(s.scratch.size(), threads_wanted());
  s.scratch.resize(threads);
  s.counts.resize(threads);
  for (PairScratch& scratch : s.scratch) scratch.reserve(s.block_pairs);
}

std::int64_t Engine::pass_order_moves() const {
  std::int64_t total = 0;
  for (const ThreadCounts& c : state_->counts) total += c.moves;
  return total;
}

std::int64_t Engine::blocks_taken_over() const {
  std::int64_t total = 0;
  for (const ThreadCounts& c : state_->counts) total += c.taken_over;
  return total;
}

std::int64_t Engine::pairs_outside_their_segment() const {
  std::int64_t count = 0;
  for (const BlockSegments& seg : state_->block_segments)
    for (int k = seg.begin; k < seg.end; ++k) count += state_->slots.kind[k] != seg.kind_at(k);
  return count;
}

void PairScratch::reserve(std::size_t pairs) {
  if (deferred.size() >= pairs) return;
  deferred.resize(pairs);
  touching_queue.resize(pairs);
  vdw_queue.resize(pairs);
}

// Which laws a force kernel composes, as types for the passes.
template <bool kN, bool kT, bool kR, bool kA, bool kE, bool kC>
struct LawSet {
  static constexpr bool normal = kN, tangential = kT, rolling = kR, adhesion = kA, energy = kE, clipped = kC;
};

// One thread's blocks of the pair pass and of the gather pass (each a team's job), on the
// thread's own copy of the pass, whose pointers then stay in registers.
//
// Runtime dispatch: an AVX-512 (x86-64-v4) or AVX2 (x86-64-v3) clone where the CPU has it, the
// baseline elsewhere, so the default build stays portable. FMA contraction is off (CMakeLists),
// so every clone rounds alike. The AVX-512 clone is the faster even with four-wide lanes: its 32
// vector registers hold the lanes' state that spills in AVX2. The passes' methods are forced
// inline into each clone (pair_pass.hpp). The clones are these functions, not the job's lambda
// (compiled for the baseline, it only calls them).
template <class L>
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
void pair_blocks(const PairPass<L>& pass, PassState& state, Claims& claims) {
  const int thread = claims.thread();
  PairPass<L> pairs = pass;
  pairs.use(state.scratch[thread], state.counts[thread]);
  std::int64_t* const taken_over = &state.counts[thread].taken_over;
  for (BlockRun run = state.schedule.run(BlockPass::pairs, claims, taken_over); run.next();) pairs.block(run.block());
}

template <class L>
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
void gather_blocks(const GatherPass<L>& pass, PassState& state, Claims& claims) {
  GatherPass<L> gather = pass;
  std::int64_t* const taken_over = &state.counts[claims.thread()].taken_over;
  for (BlockRun run = state.schedule.run(BlockPass::gather, claims, taken_over); run.next();) gather.block(run.block());
}

template <bool kN, bool kT, bool kR, bool kA, bool kE, bool kC>
void Engine::compute_forces(double history_dt, double kick) {
  using L = LawSet<kN, kT, kR, kA, kE, kC>;
  PassState& state = *state_;
  const int blocks = block_count(int(world_.particles.size()));
  if constexpr (kE) state.block_tally.assign(2 * blocks, EnergyTally{});
  const int threads = int(world_.particles.size()) > kSoloRows ? threads_wanted() : 1;
  if (int(state.scratch.size()) < threads) prepare_threads();
  const bool timed = options_.time_passes;
  const double started = timed ? seconds_now() : 0.0;
  state.schedule.start_forces(blocks, threads);
  const PairPass<L> pair_pass(world_.particles, list_, state, pair_mix_.data(), history_dt);
  const GatherPass<L> gather_pass(world_, list_, state, wall_mix_.data(), history_dt, kick);
  Team& team = Team::shared();
  team.run(threads, blocks, state.schedule.starts(BlockPass::pairs),
           [&](Claims& claims) { pair_blocks(pair_pass, state, claims); });
  const double pairs_done = timed ? seconds_now() : 0.0;
  team.run(threads, blocks, state.schedule.starts(BlockPass::gather),
           [&](Claims& claims) { gather_blocks(gather_pass, state, claims); });

  state.schedule.finish_forces();
  if constexpr (kE)
    for (const auto& t : state.block_tally) tally_.add(t);
  if (timed) {
    pass_seconds_.pairs += pairs_done - started;
    pass_seconds_.gather += seconds_now() - pairs_done;
  }
}

void Engine::forces(double history_dt, double kick) {
  forces_current_ = true;
  // Compile-time composition of the laws: one instantiation per combination.
  using Fn = void (Engine::*)(double, double);
  static const Fn table[32] = {
#define FF_ENTRY(i) &Engine::compute_forces<bool(i & 1), bool(i & 2), bool(i & 4), bool(i & 8), bool(i & 16), false>
      FF_ENTRY(0),  FF_ENTRY(1),  FF_ENTRY(2),  FF_ENTRY(3),  FF_ENTRY(4),  FF_ENTRY(5),
      FF_ENTRY(6),  FF_ENTRY(7),  FF_ENTRY(8),  FF_ENTRY(9),  FF_ENTRY(10), FF_ENTRY(11),
      FF_ENTRY(12), FF_ENTRY(13), FF_ENTRY(14), FF_ENTRY(15), FF_ENTRY(16), FF_ENTRY(17),
      FF_ENTRY(18), FF_ENTRY(19), FF_ENTRY(20), FF_ENTRY(21), FF_ENTRY(22), FF_ENTRY(23),
      FF_ENTRY(24), FF_ENTRY(25), FF_ENTRY(26), FF_ENTRY(27), FF_ENTRY(28), FF_ENTRY(29),
      FF_ENTRY(30), FF_ENTRY(31),
#undef FF_ENTRY
  };
  // yade_viscel: the clipped normal law, never with rolling or adhesion (the case parser and
  // the constructor refuse them), so only the normal/tangential/energy combinations exist.
  static const Fn viscel_table[8] = {
#define FF_VISCEL(i) &Engine::compute_forces<bool(i & 1), bool(i & 2), false, false, bool(i & 4), true>
      FF_VISCEL(0), FF_VISCEL(1), FF_VISCEL(2), FF_VISCEL(3),
      FF_VISCEL(4), FF_VISCEL(5), FF_VISCEL(6), FF_VISCEL(7),
#undef FF_VISCEL
  };
  if (laws_.profile == model::Profile::yade_viscel) {
    const int v = int(laws_.normal) | int(laws_.tangential) << 1 | int(options_.track_energy) << 2;
    (this->*viscel_table[v])(history_dt, kick);
    return;
  }
  const int index = int(laws_.normal) | int(laws_.tangential) << 1 | int(laws_.rolling) << 2 |
                    int(laws_.adhesion) << 3 | int(options_.track_energy) << 4;
  (this->*table[index])(history_dt, kick);
}

void Engine::step() {
  Particles& p = world_.particles;
  const int n = int(p.size());
  const double dt = options_.dt;
  const double half = 0.5 * dt;
  const bool timed = options_.time_passes;
  const double started = timed ? seconds_now() : 0.0;
  double max_d2 = 0.0;
  const int blocks = block_count(n);
  BlockSchedule& schedule = state_->schedule;
  const int threads = n > kSoloRows ? threads_wanted() : 1;
  schedule.start_drift(blocks, threads);
  std::vector<double>& block_d2 = state_->block_d2;
  block_d2.assign(blocks, 0.0);
  // Shares balanced by the blocks' measured drift costs. They start as the gather's (each
  // thread drifts the particles whose forces it has just summed, in its cache; an even split by
  // count moved them between the cores) and move to where the two threads finish together: the
  // particles the other thread read in the pair pass cost their owner a cache line's return.
  Team::shared().run(threads, blocks, schedule.starts(BlockPass::drift), [&](Claims& claims) {
    // raw pointers, as in the gather
    Vec3* const x = p.x.data();
    Vec3* const v = p.v.data();
    Vec3* const w = p.w.data();
    const Vec3* const f = p.f.data();
    const Vec3* const t = p.t.data();
    const double* const inv_mass = p.inv_mass.data();
    const double* const inv_inertia = p.inv_inertia.data();
    const Vec3* const reference_x = reference_x_.data();
    for (BlockRun run = schedule.run(BlockPass::drift, claims, nullptr); run.next();) {
      const int b = run.block(), end = std::min(n, (b + 1) * kBlock);
      double d2 = 0.0;
      for (int i = b * kBlock; i < end; ++i) {
        v[i] += half * inv_mass[i] * f[i];
        w[i] += half * inv_inertia[i] * t[i];
        x[i] += dt * v[i];
        d2 = std::max(d2, (x[i] - reference_x[i]).squaredNorm());
      }
      block_d2[b] = d2;
    }
  });
  for (double d2 : block_d2) max_d2 = std::max(max_d2, d2);
  schedule.finish_drift();
  world_.time += dt;
  ++steps_;
  const bool due = rebuild_pending_ || std::sqrt(max_d2) + max_wall_displacement() > 0.5 * options_.skin;
  const double drifted = timed ? seconds_now() : 0.0;
  if (due) rebuild();
  if (timed) {
    pass_seconds_.drift += drifted - started;
    pass_seconds_.rebuild += seconds_now() - drifted;
  }
  forces(dt, half);
}

void Engine::run(std::int64_t steps) {
  for (std::int64_t s = 0; s < steps; ++s) step();
}

EnergyLedger Engine::energy() const {
  const Particles& p = world_.particles;
  EnergyLedger e;
  for (std::size_t i = 0; i < p.size(); ++i) {
    e.kinetic_translational += 0.5 * p.mass[i] * p.v[i].squaredNorm();
    e.kinetic_rotational += 0.5 / p.inv_inertia[i] * p.w[i].squaredNorm();
    e.gravitational -= p.mass[i] * world_.gravity.dot(p.x[i]);
  }
  auto add = [&](const model::ContactEnergy& c) {
    e.elastic_normal += c.normal;
    e.elastic_shear += c.shear;
    e.elastic_rolling += c.rolling;
    e.vdw_potential += c.adhesion;
  };
  const std::vector<model::ContactHistory> history = pair_histories();
  // each pair's constants in list order, from its slot
  const PassState& s = *state_;
  std::vector<model::PairConstants> constants(s.pass_pairs.size());
  for (int k = 0; k < int(s.pass_pairs.size()); ++k)
    constants[s.pass_pairs[k].pair] = {s.slots.req[k], s.slots.kn[k], s.slots.eta_n[k]};
  for (int i = 0; i < int(p.size()); ++i) {
    for (int q = list_.row_begin[i]; q < list_.row_begin[i + 1]; ++q) {
      const int j = list_.partner[q];
      const double dist = (p.x[j] + list_.shift(q) - p.x[i]).norm();
      const double overlap = p.radius[i] + p.radius[j] - dist;
      const auto c = model::coefficients(pair_mix_[p.species[i] * species_count_ + p.species[j]], constants[q]);
      if (overlap > 0.0 || laws_.adhesion) add(model::contact_energy(laws_, c, overlap, history[q]));
    }
    for (int c = list_.wall_begin[i]; c < list_.wall_begin[i + 1]; ++c) {
      const Wall& w = world_.walls[list_.wall_index[c]];
      Vec3 nrm;
      double dist = 0.0;
      if (!w.active || !w.surface_distance(p.x[i], world_.time, nrm, dist)) continue;
      const auto coefficients = model::wall_coefficients(
          wall_mix_[p.species[i] * int(world_.wall_materials.size()) + w.material], p.radius[i], p.mass[i]);
      model::Laws s_wall = laws_;
      s_wall.adhesion = laws_.adhesion && w.adhesion;
      add(model::contact_energy(s_wall, coefficients, p.radius[i] - dist, s.wall_history[c]));
    }
  }
  e.dissipated_normal_dashpot = tally_.normal_dashpot;
  e.dissipated_shear_dashpot = tally_.shear_dashpot;
  e.dissipated_sliding = tally_.sliding;
  e.dissipated_rolling = tally_.rolling;
  e.wall_work = tally_.wall_work;
  return e;
}

}  // namespace ff
