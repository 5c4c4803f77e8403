#pragma once
// The threads the step and the neighbour search run on: one team of workers for the process. A
// job is cut into blocks that the threads claim one at a time; the caller runs blocks too and
// returns once every block is done. A worker joins a job when it is running and is never
// waited for when it is not: a worker that another process keeps off its core holds the caller
// up only while it holds a block it has claimed. Which thread runs a block never changes a
// result (each block writes only its own outputs). When the caller waits that long for such a
// block (Team::kStall), the team runs the next jobs on the caller alone for a while, from 1 ms
// after a first stall to 1 s after stalls that come back each time the workers rejoin, so a run
// on a machine whose other cores are taken runs about as fast as one thread would.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace ff {

// How many threads runs use. set_threads(n), n >= 1, fixes n (`fineflow run --threads`); 0, the
// default, lets each engine pick from its work (threads_for_particles), at most
// threads_available().
void set_threads(int n);
int threads_set();
// The cores this process may use, or OMP_NUM_THREADS where it is set (as batch systems do).
int threads_available();
// The engine's own pick for a world of `particles` particles (docs/architecture.md, "Blocks and threads"):
// one thread below kParticlesPerThread particles per thread.
inline constexpr int kParticlesPerThread = 2048;
int threads_for_particles(int particles);

namespace team_detail {
struct Job;
}

// One thread's blocks of one job: its own share first, in order, then what is left at the end
// of each other thread's share, from the end down, so the shares stay contiguous (each thread
// works on its own part of the data) and a thread held back is helped where it would have
// finished. Each block goes to exactly one thread (claims tagged with the job's generation).
class Claims {
 public:
  Claims(const team_detail::Job& job, int thread);
  int thread() const { return thread_; }
  // Whether the last block came from another thread's share.
  bool taking_over() const { return other_ > 0; }
  // The next block to run, or -1 when every block is taken. Call done() after each block.
  inline __attribute__((always_inline)) int next() {
    if (solo_) return next_ < end_ ? next_++ : -1;
    if (other_ == 0) {
      if (next_ < end_ && take(next_)) return next_++;
      enter_other(1);
    }
    while (other_ < threads_) {
      if (down_ >= low_ && take(down_)) return down_--;
      enter_other(other_ + 1);
    }
    return -1;
  }
  void done();

 private:
  bool take(int b);
  void enter_other(int other);
  const team_detail::Job& job_;
  int thread_, threads_;
  bool solo_;
  int other_ = 0, next_ = 0, end_ = 0, low_ = 0, down_ = -1;
};

namespace team_detail {
struct Job {
  std::uint64_t generation = 0;
  int threads = 1, blocks = 0;
  const int* starts = nullptr;  // thread t's share is blocks [starts[t], starts[t + 1])
  std::atomic<std::uint64_t>* claims = nullptr;
  void (*invoke)(const void* body, Claims& claims) = nullptr;
  const void* body = nullptr;
  mutable std::atomic<int> done{0};
};
}  // namespace team_detail

class Team {
 public:
  // The caller waiting this long for a block another thread holds means that thread's core is
  // taken: a block takes tens of microseconds, a descheduled thread milliseconds.
  static constexpr double kStall = 5e-4;
  static constexpr double kFirstSolo = 1e-3, kLongestSolo = 1.0;  // seconds on the caller alone

  static Team& shared();
  ~Team();

  // How many threads a job that wants `wanted` gets now: 1 while the team runs on the caller
  // alone after a stall.
  int threads_now(int wanted);

  // Runs body(Claims&) on `threads` threads (the caller and up to threads - 1 workers) over
  // `blocks` blocks, thread t's share being [starts[t], starts[t + 1]) (threads + 1 entries;
  // null: an even split by count). Returns when every block is done.
  template <class Body>
  void run(int threads, int blocks, const int* starts, const Body& body) {
    run_job(threads, blocks, starts, &body,
            [](const void* b, Claims& claims) { (*static_cast<const Body*>(b))(claims); });
  }
  // Blocks of the jobs that the caller waited kStall or longer for (held by another thread)
  // since the process started.
  std::int64_t stalls() const { return stalls_; }

 private:
  Team() = default;
  void run_job(int threads, int blocks, const int* starts, const void* body,
               void (*invoke)(const void*, Claims&));
  void ensure_workers(int workers);
  void work(int index);
  void stalled(double now);

  struct Worker;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::vector<std::atomic<std::uint64_t>> claims_;
  std::vector<int> even_starts_;
  std::atomic<const team_detail::Job*> job_{nullptr};
  std::atomic<std::uint32_t> signal_{0};  // changes with every job; sleeping workers wait on it
  std::atomic<int> pinned_{0};            // workers holding a pointer to the job
  std::atomic<int> sleepers_{0};
  std::atomic<bool> stop_{false};
  std::uint64_t generation_ = 0;
  std::int64_t stalls_ = 0;
  std::atomic<bool> busy_{false};  // a job is under way (a second caller runs its job alone)
  // the caller alone until solo_until_ (steady clock seconds), the last solo period's length
  double solo_until_ = 0.0, solo_ = 0.0, rejoined_ = -1.0;
};

}  // namespace ff
