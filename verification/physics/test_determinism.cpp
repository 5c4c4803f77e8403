// Determinism across thread counts (docs/architecture.md, "How the step runs"): a polydisperse assembly
// with every slot on (vdW included) falling onto a floor in a y-periodic box, run from identical
// inputs with one and with two threads, must give bit-identical states.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "core/engine/engine.hpp"
#include "core/threads/team.hpp"

namespace ff {
namespace {

// ~600 particles, radii 10-40 um, on a jittered lattice with no initial overlap (each sphere
// stays inside its own lattice cell), thrown downwards with random velocities and spins so that
// many collisions, sliding contacts, vdW contacts and floor impacts happen within the run.
World falling_assembly() {
  World w;
  model::Material mat;
  w.species = {mat};
  w.wall_materials = {mat};
  const double r_min = 10e-6, r_max = 40e-6;
  const double a = 2.0 * r_max + 3e-6;  // lattice spacing
  const int nx = 10, ny = 6, nz = 10;
  w.box.lo = Vec3(0.0, 0.0, 0.0);
  w.box.hi = Vec3(nx * a, ny * a, nz * a);
  w.box.periodic = {false, true, false};
  Wall floor;
  floor.name = "floor";
  w.walls.push_back(floor);
  std::mt19937_64 rng(424242);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), radius(r_min, r_max);
  std::int64_t id = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double r = radius(rng);
        const double room = 0.5 * a - r - 0.5e-6;  // jitter that keeps the sphere in its cell
        const Vec3 centre((i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a);
        const Vec3 x = centre + room * Vec3(unit(rng), unit(rng), unit(rng));
        const Vec3 v = Vec3(unit(rng), unit(rng), unit(rng) - 1.5);
        const Vec3 spin = 2e4 * Vec3(unit(rng), unit(rng), unit(rng));
        w.particles.add(id, 0, r, mat.density, x, v, spin);
        id += 3;  // ids are not indices
      }
  return w;
}

struct RunResult {
  std::vector<std::int64_t> id;
  std::vector<Vec3> x, v, w;
  EnergyLedger energy;
  std::int64_t rebuilds;
  std::int64_t moves;  // pairs moved from one segment of the pass order to another
  std::int64_t taken_over;  // blocks a thread ran from another thread's share
  std::int64_t most_outside_segments;  // pairs outside their kind's segment, most at any checked step
  int loaded_contacts;  // pairs and wall contacts holding a shear spring at the end
};

RunResult run(const World& world, int threads, int steps, bool time_passes = false) {
  set_threads(threads);
  model::Laws laws;  // all on, vdW included
  EngineOptions opt;
  opt.dt = 0.2 * timestep_bound(world, laws).dt_critical;
  opt.time_passes = time_passes;
  Engine e(world, laws, opt);
  RunResult r;
  r.most_outside_segments = e.pairs_outside_their_segment();
  for (int s = 0; s < steps; ++s) {
    e.step();
    if (s % 25 == 0) r.most_outside_segments = std::max(r.most_outside_segments, e.pairs_outside_their_segment());
  }
  const Particles& p = e.world().particles;
  for (std::int64_t id : world.particles.id) {
    const int i = e.index_of(id);
    r.id.push_back(id);
    r.x.push_back(p.x[i]);
    r.v.push_back(p.v[i]);
    r.w.push_back(p.w[i]);
  }
  r.energy = e.energy();
  r.rebuilds = e.rebuilds();
  r.moves = e.pass_order_moves();
  r.taken_over = e.blocks_taken_over();
  r.loaded_contacts = 0;
  for (const auto& h : e.pair_histories()) r.loaded_contacts += h.shear.squaredNorm() > 0.0;
  for (const auto& h : e.wall_histories()) r.loaded_contacts += h.shear.squaredNorm() > 0.0;
  return r;
}

// Particles whose position, velocity or spin differ between two runs (the first few reported).
int particles_differing(const RunResult& a, const RunResult& b, const std::string& label) {
  int mismatched = 0;
  for (std::size_t k = 0; k < a.id.size(); ++k) {
    const bool same = a.x[k] == b.x[k] && a.v[k] == b.v[k] && a.w[k] == b.w[k];
    if (!same && mismatched++ < 5)
      ADD_FAILURE() << label << ": particle " << a.id[k] << " differs: x " << a.x[k].transpose() << " vs "
                    << b.x[k].transpose() << "; v " << a.v[k].transpose() << " vs " << b.v[k].transpose();
  }
  return mismatched;
}

TEST(Determinism, OneAndTwoThreadsGiveBitIdenticalStates) {
  const World world = falling_assembly();
  ASSERT_EQ(world.particles.size(), 600u);
  const int steps = 3000;
  const int before = threads_set();
  const RunResult one = run(world, 1, steps);
  const RunResult two = run(world, 2, steps);
  set_threads(before);

  // The run must have done something worth comparing: many list rebuilds (so re-sorting and
  // history carry-over are exercised), pairs moved between pass-order segments, loaded contacts,
  // and real dissipation.
  EXPECT_GT(one.rebuilds, 50);
  EXPECT_GT(one.moves, 0);
  // the moves leave every pair in its kind's segment after each pass, at any thread count
  EXPECT_EQ(one.most_outside_segments, 0);
  EXPECT_EQ(two.most_outside_segments, 0);
  EXPECT_GT(one.loaded_contacts, 10);
  EXPECT_GT(one.energy.dissipated_normal_dashpot, 0.0);
  EXPECT_GT(one.energy.dissipated_sliding, 0.0);
  EXPECT_GT(one.energy.dissipated_rolling, 0.0);
  EXPECT_GT(one.energy.dissipated(), 0.2 * one.energy.kinetic_translational);

  EXPECT_EQ(particles_differing(one, two, "2 threads"), 0) << "particles with a different state at 2 threads";
  EXPECT_EQ(one.rebuilds, two.rebuilds);
  EXPECT_EQ(one.moves, two.moves);
  EXPECT_EQ(one.loaded_contacts, two.loaded_contacts);
  // the ledger is summed in a fixed order too
  EXPECT_EQ(one.energy.dissipated_normal_dashpot, two.energy.dissipated_normal_dashpot);
  EXPECT_EQ(one.energy.dissipated_shear_dashpot, two.energy.dissipated_shear_dashpot);
  EXPECT_EQ(one.energy.dissipated_sliding, two.energy.dissipated_sliding);
  EXPECT_EQ(one.energy.dissipated_rolling, two.energy.dissipated_rolling);
  EXPECT_EQ(one.energy.stored(), two.energy.stored());
}

// A thread that finishes its share of a pass takes over the blocks left in another's. With
// three threads (on this project's two cores one of them is often descheduled mid-pass) blocks
// are taken over all the time, in an order no two runs share; the states stay bit-identical.
TEST(Determinism, BlocksTakenOverFromAnotherThreadChangeNothing) {
  const World world = falling_assembly();
  const int steps = 1500;
  const int before = threads_set();
  const RunResult one = run(world, 1, steps);
  const RunResult three = run(world, 3, steps);
  set_threads(before);
  EXPECT_EQ(one.taken_over, 0);
  EXPECT_GT(three.taken_over, 0) << "no block was taken over: the test did not exercise it";
  EXPECT_EQ(particles_differing(one, three, "3 threads"), 0) << "particles with a different state at 3 threads";
  EXPECT_EQ(one.moves, three.moves);
  EXPECT_EQ(one.energy.dissipated(), three.energy.dissipated());
  EXPECT_EQ(one.energy.stored(), three.energy.stored());
}

// The engine picks one thread for a world this small unless the count is set.
TEST(Determinism, ASmallWorldRunsOnOneThreadUnlessSet) {
  const World world = falling_assembly();
  const int before = threads_set();
  model::Laws laws;
  EngineOptions opt;
  opt.dt = 0.2 * timestep_bound(world, laws).dt_critical;
  set_threads(0);
  EXPECT_EQ(Engine(world, laws, opt).threads_wanted(), 1);
  set_threads(2);
  EXPECT_EQ(Engine(world, laws, opt).threads_wanted(), 2);
  set_threads(before);
}

// The pass timers (benchmarks) only read the clock: a timed run is the same run.
TEST(Determinism, TimingThePassesChangesNothing) {
  const World world = falling_assembly();
  const int before = threads_set();
  const RunResult plain = run(world, 1, 600);
  const RunResult timed = run(world, 2, 600, true);
  set_threads(before);
  EXPECT_EQ(particles_differing(plain, timed, "timed"), 0) << "particles with a different state when timed";
  EXPECT_EQ(plain.energy.dissipated(), timed.energy.dissipated());
}

}  // namespace
}  // namespace ff
