// Whole-engine throughput on the real case: the paper-scale spreading pile (Psi 3.8% by default,
// fines included) from its `deposited` stage, its walls, the blade moving. Reports particle-steps
// per second at 1 and 2 threads, pairs per particle, the share of touching / vdW-only /
// skin-only pairs, and the wall time of each pass. A benchmark, not a test: it asserts nothing.
#include <sched.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "core/cases/deposition.hpp"
#include "core/cases/scene.hpp"
#include "core/cases/spreading.hpp"
#include "core/engine/engine.hpp"
#include "core/threads/team.hpp"
#include "core/cases/case_file.hpp"
#include "core/io/provenance.hpp"
#include "core/io/snapshot.hpp"

namespace {

using namespace ff;

// One-thread runs are pinned (the two vCPUs of this VM differ in speed minute to minute).
bool pin_to(int cpu) {
  if (cpu < 0) return true;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  return sched_setaffinity(0, sizeof one, &one) == 0;
}

// Where the list's pairs stand: in contact, within the vdW range only, or within the skin only.
struct PairShares {
  double per_particle = 0.0, touching = 0.0, vdw_only = 0.0, skin_only = 0.0;
  double wall_candidates_per_particle = 0.0;
};

PairShares pair_shares(const Engine& e) {
  const Particles& p = e.world().particles;
  const NeighbourList& list = e.neighbours();
  std::size_t touching = 0, vdw_only = 0;
  for (int i = 0; i < int(p.size()); ++i)
    for (int q = list.row_begin[i]; q < list.row_begin[i + 1]; ++q) {
      const int j = list.partner[q];
      const double gap = (p.x[j] + list.shift(q) - p.x[i]).norm() - p.radius[i] - p.radius[j];
      const double req = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
      if (gap < 0.0)
        ++touching;
      else if (gap <= model::interaction_range(e.laws(), req))
        ++vdw_only;
    }
  const double pairs = double(list.pair_count()), n = double(p.size());
  PairShares s;
  s.per_particle = pairs / n;
  if (pairs > 0) {
    s.touching = double(touching) / pairs;
    s.vdw_only = double(vdw_only) / pairs;
    s.skin_only = 1.0 - s.touching - s.vdw_only;
  }
  s.wall_candidates_per_particle = double(list.wall_index.size()) / n;
  return s;
}

struct Run {
  int threads = 0;
  double rate = 0.0;  // particle-steps per wall second
  std::int64_t rebuilds = 0;
  double moves_per_step = 0.0;  // pairs moved to another segment of the pass order, per step
  PassSeconds passes;
  PairShares shares;
};

Run run_timed(const World& pile, const cases::SpreadingCase& c, int threads, int warmup, int steps) {
  set_threads(threads);
  World world = pile;
  cases::start_blade(world, c);
  const model::TimestepBound bound = timestep_bound(world, c.common.laws);
  EngineOptions o = cases::engine_options(c.common, bound);
  o.time_passes = true;
  o.overlap_tolerance = 1.0;  // a settled pile is legitimately overlapped
  Engine e(std::move(world), c.common.laws, o);
  e.run(warmup);  // the springs the snapshot does not carry build up again
  const PassSeconds before = e.pass_seconds();
  const std::int64_t rebuilds = e.rebuilds();
  const std::int64_t moves = e.pass_order_moves();
  const auto t0 = std::chrono::steady_clock::now();
  e.run(steps);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Run r;
  r.threads = threads;
  r.rate = double(steps) * double(e.world().particles.size()) / s;
  r.rebuilds = e.rebuilds() - rebuilds;
  r.moves_per_step = double(e.pass_order_moves() - moves) / double(steps);
  const PassSeconds& after = e.pass_seconds();
  r.passes = {after.drift - before.drift, after.rebuild - before.rebuild, after.pairs - before.pairs,
              after.gather - before.gather};
  r.shares = pair_shares(e);
  return r;
}

// The pile at the end of deposition: read from `file`, or deposited to the case's settling
// criterion (at 0.5 x the stability bound) and written there.
World deposited_pile(const cases::SpreadingCase& c, const std::string& file) {
  World world = cases::initial_world(c);
  if (std::filesystem::exists(file)) {
    const io::Snapshot s = io::read_snapshot(file);
    if (s.particles.size() != world.particles.size())
      throw std::runtime_error(file + " holds " + std::to_string(s.particles.size()) + " particles, the case " +
                               std::to_string(world.particles.size()) + ": delete it or pass --pile");
    for (const auto& row : s.particles) {
      if (row.id < 0 || row.id >= std::int64_t(world.particles.size()) || world.particles.id[row.id] != row.id)
        throw std::runtime_error(file + ": particle id " + std::to_string(row.id) + " is not one of the case's");
      world.particles.x[row.id] = row.x;
      world.particles.v[row.id] = row.v;
      world.particles.w[row.id] = row.w;
    }
    world.time = s.header.at("time").get<double>();
    std::printf("pile: %s (%zu particles, t = %.4g s)\n", file.c_str(), world.particles.size(), world.time);
    return world;
  }
  std::printf("pile: depositing %zu particles (once; cached in %s)\n", world.particles.size(), file.c_str());
  std::fflush(stdout);
  // at half the stability bound, as the bench bed settles: the path to the pile need not be
  // accurate, only the pile (the timed runs use the case's own dt)
  cases::CommonSpec deposition = c.common;
  deposition.timestep.safety = 0.5;
  Engine e = cases::make_engine(world, deposition);
  const cases::SettleResult r = cases::settle(e, c.deposition.ke_threshold, c.deposition.min_time,
                                              c.deposition.max_time, 200, c.common.output.progress_seconds);
  std::printf("pile: %s after %lld steps, mean KE %.3g J\n", r.settled ? "settled" : "NOT settled",
              static_cast<long long>(r.steps), r.mean_kinetic_energy);
  const World& settled = e.world();
  io::write_snapshot(file, {io::snapshot_header(settled, "deposited", e.steps(), "core"), io::snapshot_rows(settled)});
  for (const auto& row : io::snapshot_rows(settled)) {
    world.particles.x[row.id] = row.x;
    world.particles.v[row.id] = row.v;
    world.particles.w[row.id] = row.w;
  }
  world.time = settled.time;
  return world;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fineflow spreading throughput benchmark (the paper-scale pile from its deposited stage)"};
  double psi = 3.8;
  std::int64_t seed = 1;
  std::string scale = "paper", pile_file;
  int steps = 2000, warmup = 200, cpu = 0;
  std::vector<int> thread_counts{1, 2};
  app.add_option("--psi", psi, "fine fraction, percent")->check(CLI::Range(0.0, 100.0));
  app.add_option("--seed", seed, "the case's seed");
  app.add_option("--scale", scale, "case scale")->check(CLI::IsMember({"smoke", "quick", "paper"}));
  app.add_option("--steps", steps, "timed steps per run")->check(CLI::PositiveNumber);
  app.add_option("--warmup", warmup, "steps before the timed ones")->check(CLI::NonNegativeNumber);
  app.add_option("--threads", thread_counts, "thread counts to run, in order (1,2)")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  app.add_option("--pile", pile_file, "deposited pile snapshot (deposited and cached if missing)");
  app.add_option("--cpu", cpu, "core the one-thread runs are pinned to; -1: not pinned")
      ->check(CLI::Range(-1, CPU_SETSIZE - 1));
  CLI11_PARSE(app, argc, argv);

  char psi_label[32];
  std::snprintf(psi_label, sizeof psi_label, "%g", psi);
  for (char* ch = psi_label; *ch; ++ch)
    if (*ch == '.') *ch = 'p';
  if (pile_file.empty())
    pile_file = "bench_spreading_" + scale + "_psi" + psi_label + "_s" + std::to_string(seed) + ".csv";

  const io::json document{{"case_type", "spreading"},
                          {"scale", scale},
                          {"seed", seed},
                          {"fine_fraction", std::round(psi * 1e10) / 1e12}};
  const cases::SpreadingCase c = *cases::parse_case(document).as<cases::SpreadingCase>();
  World pile;
  try {
    pile = deposited_pile(c, pile_file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }

  cpu_set_t all;
  sched_getaffinity(0, sizeof all, &all);
  std::vector<Run> runs;
  for (int threads : thread_counts) {
    if (threads == 1 && !pin_to(cpu)) {
      std::fprintf(stderr, "--cpu %d: cannot pin to that core (see nproc); pass another or -1\n", cpu);
      return 2;
    }
    runs.push_back(run_timed(pile, c, threads, warmup, steps));
    sched_setaffinity(0, sizeof all, &all);
  }

  const io::json prov = io::provenance();
  std::int64_t fines = 0;
  for (int s : pile.particles.species) fines += s == 1;
  const model::TimestepBound bound = timestep_bound(pile, c.common.laws);
  std::printf("\nspreading throughput, %s scale, Psi %g%%, seed %lld: %zu particles (%lld fine), dt = %.3g s, "
              "%d timed steps after %d, code %s (%s)\n",
              scale.c_str(), psi, static_cast<long long>(seed), pile.particles.size(),
              static_cast<long long>(fines), cases::engine_options(c.common, bound).dt, steps, warmup,
              prov["code_version"].get<std::string>().c_str(), prov["build_type"].get<std::string>().c_str());
  if (cpu >= 0) std::printf("one-thread runs pinned to cpu %d\n", cpu);
  std::printf("  %-8s %12s %9s %9s %8s %8s %8s %8s  %s\n", "threads", "p-steps/s", "rebuilds", "moves", "drift",
              "rebuild", "pairs", "gather", "(moves: pairs per step; seconds per pass; x of 1 thread)");
  for (const Run& r : runs) {
    std::printf("  %-8d %12.3e %9lld %9.2f %8.3f %8.3f %8.3f %8.3f", r.threads, r.rate,
                static_cast<long long>(r.rebuilds), r.moves_per_step, r.passes.drift, r.passes.rebuild, r.passes.pairs, r.passes.gather);
    if (r.threads != 1)
      for (const Run& one : runs)
        if (one.threads == 1) {
          std::printf("  x%.2f", r.rate / one.rate);
          break;
        }
    std::printf("\n");
  }
  if (!runs.empty()) {
    const PairShares& s = runs.back().shares;
    std::printf("pairs at the end: %.2f per particle, touching %.1f%%, vdW-only %.1f%%, skin-only %.1f%%; "
                "%.2f wall candidates per particle\n",
                s.per_particle, 100.0 * s.touching, 100.0 * s.vdw_only, 100.0 * s.skin_only,
                s.wall_candidates_per_particle);
  }
  return 0;
}
