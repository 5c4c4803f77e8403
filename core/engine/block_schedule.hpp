#pragma once
// The thread policy of the step's block passes (the pair pass, the gather pass, the drift),
// written once; internal to core/engine. Rows are cut into fixed blocks, so no sum depends on
// the thread count. Each thread takes one contiguous share of the blocks, balanced by what the
// blocks cost, so the two force passes' shares nearly coincide and a thread sums the forces of
// rows whose pairs it computed, in its own cache; then it helps with what is left of the
// others' shares (the team's Claims). Which thread runs a block never changes a result.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <tuple>
#include <utility>
#include <vector>

#include "core/model/vec.hpp"
#include "core/threads/team.hpp"

namespace ff {

inline constexpr int kBlock = 128;       // rows per block
inline constexpr int kMeasureEvery = 8;  // every kMeasureEvery-th force pass times its blocks
// A block pass over this many rows or fewer runs on the caller alone: its blocks take a few
// microseconds, less than publishing the job and waiting for a worker (docs/architecture.md,
// "Blocks and threads").
inline constexpr int kSoloRows = 4 * kBlock;

inline int block_count(int rows) { return (rows + kBlock - 1) / kBlock; }

inline double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Blocks [begin, end) of thread `thread` of `threads`: contiguous, and about equal in cost by the
// blocks' cost prefix sums `before` (size blocks + 1).
inline std::pair<int, int> share(const std::vector<double>& before, int thread, int threads) {
  const int blocks = int(before.size()) - 1;
  const auto first_from = [&](int t) {
    const double target = before[blocks] * t / threads;
    return int(std::lower_bound(before.begin(), before.end(), target) - before.begin());
  };
  return {std::min(blocks, first_from(thread)), thread + 1 == threads ? blocks : std::min(blocks, first_from(thread + 1))};
}

// The calling thread's blocks of one pass, as a loop: `for (BlockRun run = ...; run.next();)
// work(run.block());`. Times each block when the pass is timed, and counts the blocks taken
// over from another thread's share (the team's claims, core/threads/team.hpp).
class BlockRun {
 public:
  BlockRun(Claims& claims, double* seconds, std::int64_t* taken_over)
      : claims_(claims), seconds_(seconds), taken_over_(taken_over) {}
  FF_INLINE bool next() {
    if (block_ >= 0) {
      if (seconds_) seconds_[block_] = seconds_now() - started_;
      claims_.done();
    }
    block_ = claims_.next();
    if (block_ < 0) return false;
    if (taken_over_) *taken_over_ += claims_.taking_over();
    if (seconds_) started_ = seconds_now();
    return true;
  }
  int block() const { return block_; }

 private:
  Claims& claims_;
  double* seconds_;            // each block's seconds, when the pass is timed
  std::int64_t* taken_over_;   // blocks taken over, when counted
  int block_ = -1;
  double started_ = 0.0;
};

enum class BlockPass { pairs = 0, gather = 1, drift = 2 };

// What each block cost in one pass, which the shares balance: at first its rows plus its pairs,
// then seconds measured every kMeasureEvery-th pass, each timing averaged with the last (one
// block's timing can catch an interrupt).
struct PassCosts {
  std::vector<double> cost, now;
  std::vector<double> before;  // prefix sums of cost, size blocks + 1
  bool measured = false;
  void set(const std::vector<double>& c) {
    cost = c;
    sum();
  }
  void blend_in() {
    for (std::size_t b = 0; b < cost.size(); ++b) cost[b] = measured ? 0.5 * (cost[b] + now[b]) : now[b];
    measured = true;
    sum();
  }

 private:
  void sum() {
    before.assign(cost.size() + 1, 0.0);
    for (std::size_t b = 0; b < cost.size(); ++b) before[b + 1] = before[b] + cost[b];
  }
};

class BlockSchedule {
 public:
  // At a rebuild: a pass not yet timed costs each block its rows plus its pairs (the drift
  // thereby starts on the gather's shares: each thread drifts the particles whose forces it has
  // just summed, in its cache).
  void set_counts(const std::vector<double>& rows_plus_pairs) {
    for (PassCosts& c : costs_)
      if (!c.measured) c.set(rows_plus_pairs);
  }
  // Starts the force passes (pairs, then gather) over `blocks` blocks on `threads` threads.
  void start_forces(int blocks, int threads) {
    start(blocks, threads, timing_due(blocks, threads, passes_++), {BlockPass::pairs, BlockPass::gather});
  }
  void finish_forces() {
    if (timed_) {
      costs_[int(BlockPass::pairs)].blend_in();
      costs_[int(BlockPass::gather)].blend_in();
    }
  }
  // Starts the drift, timed in the steps whose force pass is timed.
  void start_drift(int blocks, int threads) {
    start(blocks, threads, timing_due(blocks, threads, passes_), {BlockPass::drift});
  }
  void finish_drift() {
    if (timed_) costs_[int(BlockPass::drift)].blend_in();
  }
  // The threads' shares of `pass` for the team (threads + 1 boundaries).
  const int* starts(BlockPass pass) const { return starts_[int(pass)].data(); }
  // In a team's job: the calling thread's blocks of `pass` (taken_over: the thread's count of
  // blocks taken over, or null).
  BlockRun run(BlockPass pass, Claims& claims, std::int64_t* taken_over) {
    return BlockRun(claims, timed_ ? costs_[int(pass)].now.data() : nullptr, taken_over);
  }

 private:
  // Blocks are timed where there are threads to balance.
  bool timing_due(int blocks, int threads, std::int64_t pass) const {
    return blocks > 1 && threads > 1 && pass % kMeasureEvery == 0;
  }
  void start(int blocks, int threads, bool timed, std::initializer_list<BlockPass> passes) {
    timed_ = timed;
    for (BlockPass pass : passes) {
      PassCosts& c = costs_[int(pass)];
      if (timed_) c.now.assign(blocks, 0.0);
      std::vector<int>& s = starts_[int(pass)];
      s.resize(threads + 1);
      for (int t = 0; t < threads; ++t) s[t] = share(c.before, t, threads).first;
      s[threads] = blocks;
    }
  }
  PassCosts costs_[3];                // by BlockPass
  std::vector<int> starts_[3];        // by BlockPass: the threads' shares of the pass under way
  std::int64_t passes_ = 0;           // force passes so far
  bool timed_ = false;
};

}  // namespace ff
