#include "core/threads/team.hpp"

#include <omp.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

namespace ff {

namespace {

std::atomic<int> g_threads_set{0};

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

inline void relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// A worker spins this long for the next job before it sleeps: long enough to span the serial
// stretches between the passes of a step, short enough that a core it shares with another
// process goes back to that process (and an idle core lets the scheduler move a waiting caller
// onto it).
constexpr double kSpin = 5e-5;

}  // namespace

void set_threads(int n) {
  if (n < 0) throw std::invalid_argument("threads: " + std::to_string(n) + " (allowed: 0 for the engine's pick, or >= 1)");
  g_threads_set.store(n, std::memory_order_relaxed);
}

int threads_set() { return g_threads_set.load(std::memory_order_relaxed); }

// OpenMP's thread count: OMP_NUM_THREADS where it is set, else the cores in this process's
// affinity mask.
int threads_available() { return std::max(1, omp_get_max_threads()); }

int threads_for_particles(int particles) {
  return std::max(1, std::min(threads_available(), particles / kParticlesPerThread));
}

Claims::Claims(const team_detail::Job& job, int thread)
    : job_(job), thread_(thread), threads_(job.threads), solo_(job.threads == 1) {
  next_ = job.starts[thread];
  end_ = job.starts[thread + 1];
}

void Claims::done() {
  if (!solo_) job_.done.fetch_add(1, std::memory_order_release);
}

// A block is claimed by raising its tag to the job's generation: tags only grow, so a worker
// that arrives after its job has ended claims nothing (every block of that job holds a tag at
// least its generation).
bool Claims::take(int b) {
  std::atomic<std::uint64_t>& tag = job_.claims[b];
  std::uint64_t seen = tag.load(std::memory_order_relaxed);
  while (seen < job_.generation)
    if (tag.compare_exchange_weak(seen, job_.generation, std::memory_order_relaxed)) return true;
  return false;
}

void Claims::enter_other(int other) {
  other_ = other;
  if (other_ >= threads_) return;
  const int t = (thread_ + other_) % threads_;
  low_ = job_.starts[t];
  down_ = job_.starts[t + 1] - 1;
}

struct Team::Worker {
  std::thread thread;
};

Team& Team::shared() {
  static Team team;
  return team;
}

Team::~Team() {
  stop_.store(true, std::memory_order_seq_cst);
  signal_.fetch_add(1, std::memory_order_seq_cst);
  signal_.notify_all();
  for (auto& w : workers_) w->thread.join();
}

void Team::ensure_workers(int workers) {
  while (int(workers_.size()) < workers) {
    const int index = int(workers_.size()) + 1;
    workers_.push_back(std::make_unique<Worker>());
    workers_.back()->thread = std::thread([this, index] { work(index); });
  }
}

int Team::threads_now(int wanted) {
  if (wanted <= 1) return 1;
  return seconds_now() < solo_until_ ? 1 : wanted;
}

void Team::stalled(double now) {
  ++stalls_;
  // A stall soon after the workers rejoined: the core is still taken, so stay alone twice as
  // long; a stall long after: a passing one, so a short period again.
  const bool again = rejoined_ >= 0.0 && now - rejoined_ < std::max(2.0 * solo_, 0.05);
  solo_ = again ? std::min(2.0 * solo_, kLongestSolo) : kFirstSolo;
  solo_until_ = now + solo_;
  rejoined_ = -1.0;
}

void Team::run_job(int threads, int blocks, const int* starts, const void* body,
                   void (*invoke)(const void*, Claims&)) {
  if (blocks <= 0) return;
  team_detail::Job job;
  job.blocks = blocks;
  job.body = body;
  job.invoke = invoke;
  if (threads > blocks) {  // more threads than blocks: one block each at most, shares by count
    threads = blocks;
    starts = nullptr;
  }
  bool shared = threads > 1 && !busy_.exchange(true, std::memory_order_acquire);
  double now = 0.0;
  if (shared) {
    now = seconds_now();
    if (now < solo_until_) {
      shared = false;
      busy_.store(false, std::memory_order_release);
    } else if (rejoined_ < 0.0) {
      rejoined_ = now;
    }
  }
  if (!shared) {
    const int whole[2] = {0, blocks};
    job.threads = 1;
    job.starts = whole;
    Claims claims(job, 0);
    invoke(body, claims);
    return;
  }

  ensure_workers(threads - 1);
  if (int(claims_.size()) < blocks) claims_ = std::vector<std::atomic<std::uint64_t>>(blocks);
  if (!starts) {
    even_starts_.resize(threads + 1);
    for (int t = 0; t <= threads; ++t) even_starts_[t] = int(std::int64_t(blocks) * t / threads);
    starts = even_starts_.data();
  }
  job.generation = ++generation_;
  job.threads = threads;
  job.starts = starts;
  job.claims = claims_.data();
  job_.store(&job, std::memory_order_seq_cst);
  signal_.fetch_add(1, std::memory_order_seq_cst);
  if (sleepers_.load(std::memory_order_seq_cst) > 0) signal_.notify_all();
  {
    Claims claims(job, 0);
    invoke(body, claims);
  }
  if (job.done.load(std::memory_order_acquire) != blocks) {
    const double waiting = seconds_now();
    bool stall = false;
    for (unsigned spins = 1; job.done.load(std::memory_order_acquire) != blocks; ++spins) {
      relax();
      if (stall) {
        std::this_thread::yield();  // the holder's core is taken: leave this one to others
      } else if (spins % 256 == 0) {
        now = seconds_now();
        stall = now - waiting > kStall;
      }
    }
    if (stall) stalled(now);
  }
  job_.store(nullptr, std::memory_order_seq_cst);
  while (pinned_.load(std::memory_order_seq_cst) != 0) relax();
  busy_.store(false, std::memory_order_release);
}

void Team::work(int index) {
  std::uint32_t seen = signal_.load(std::memory_order_acquire);
  for (;;) {
    std::uint32_t s = signal_.load(std::memory_order_acquire);
    if (s == seen) {
      const double started = seconds_now();
      for (unsigned spins = 1; (s = signal_.load(std::memory_order_acquire)) == seen; ++spins) {
        relax();
        if (spins % 128 == 0 && seconds_now() - started > kSpin) break;
      }
      if (s == seen) {
        // A worker that starts late (a loaded host) reads as `seen` a signal that may already
        // include the shutdown's: it would sleep through it, so it looks at stop_ first. A
        // shutdown after this look changes the signal, which the wait sees.
        if (stop_.load(std::memory_order_seq_cst)) return;
        sleepers_.fetch_add(1, std::memory_order_seq_cst);
        signal_.wait(seen, std::memory_order_seq_cst);
        sleepers_.fetch_sub(1, std::memory_order_seq_cst);
        continue;
      }
    }
    seen = s;
    if (stop_.load(std::memory_order_relaxed)) return;
    // Pinned, the job cannot end under this worker: the caller clears job_ and then waits for
    // the pins to go (both sequentially consistent), so the job read here is still alive.
    pinned_.fetch_add(1, std::memory_order_seq_cst);
    const team_detail::Job* job = job_.load(std::memory_order_seq_cst);
    if (job && index < job->threads) {
      Claims claims(*job, index);
      job->invoke(job->body, claims);
    }
    pinned_.fetch_sub(1, std::memory_order_release);
  }
}

}  // namespace ff
