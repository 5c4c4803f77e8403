// Whole-engine throughput on a settled bed: 8000 particles of 45-150 um on
// a floor, periodic in y, the paper model with vdW. Reports particle-steps per second at 1 and 2
// threads and, in the same run, two reference codes on the same bed: YADE with its built-in ViscEl
// law (its fastest, no vdW) and LIGGGHTS with hooke/stiffness (linear spring-dashpot, friction,
// rolling resistance, no vdW), and the ratios. The host's speed drifts over minutes, so the
// one-thread core run and the references run back to back in rounds, each round gives its own
// ratios, and the medians over the rounds are the figures. A benchmark, not a test: it asserts
// nothing.
#include <sched.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "core/cases/deposition.hpp"
#include "core/cases/packing.hpp"
#include "core/cases/psd.hpp"
#include "core/engine/engine.hpp"
#include "core/threads/team.hpp"
#include "core/io/provenance.hpp"
#include "core/io/snapshot.hpp"

namespace {

using namespace ff;

constexpr double kLength = 1.6e-3;  // bed length (walls) and periodic width, m

World bed_world(std::size_t count, std::uint64_t seed) {
  World w;
  model::Material steel;
  steel.name = "steel";
  w.species = {steel};
  w.wall_materials = {steel};
  std::mt19937_64 rng(seed);
  const cases::PsdSampler baseline(cases::load_psd(std::string(FINEFLOW_SOURCE_DIR) + "/data/psd/baseline.csv"));
  std::vector<double> radii;
  double volume = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    const double d = baseline.draw(rng);
    radii.push_back(0.5 * d);
    volume += M_PI / 6.0 * d * d * d;
  }
  const double height = volume / (0.28 * kLength * kLength);  // insertion at solid fraction 0.28
  w.box.lo = Vec3(0.0, 0.0, 0.0);
  w.box.hi = Vec3(kLength, kLength, height);
  w.box.periodic = {false, true, false};
  const auto x = cases::insert_without_overlap(radii, w.box.lo, w.box.hi, w.box, rng);
  for (std::size_t i = 0; i < radii.size(); ++i)
    w.particles.add(std::int64_t(i), 0, radii[i], steel.density, x[i], Vec3::Zero(), Vec3::Zero());
  Wall floor, left, right;
  floor.name = "floor";
  floor.normal = Vec3::UnitZ();
  left.name = "x_lo";
  left.normal = Vec3::UnitX();
  left.adhesion = false;
  right.name = "x_hi";
  right.point = Vec3(kLength, 0.0, 0.0);
  right.normal = -Vec3::UnitX();
  right.adhesion = false;
  w.walls = {floor, left, right};
  return w;
}

// One-thread runs (core, YADE and LIGGGHTS) share one pinned core: the cores of this VM differ in
// speed by up to 30% (a busy sibling on the host), which would otherwise land in the ratios at random.
class Pinning {
 public:
  explicit Pinning(int cpu) : cpu_(cpu) { sched_getaffinity(0, sizeof all_, &all_); }
  // Returns false (and leaves the mask) if the core cannot be used.
  bool pin() const {
    if (cpu_ < 0) return true;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu_, &one);
    return sched_setaffinity(0, sizeof one, &one) == 0;
  }
  void release() const { sched_setaffinity(0, sizeof all_, &all_); }

 private:
  int cpu_;
  cpu_set_t all_;
};

struct Rate {
  double wall, cpu;  // particle-steps per second of wall time and of process CPU time per thread
};

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

Rate run_timed(const World& world, const model::Laws& laws, double dt, int threads, int steps,
               std::size_t* pairs) {
  set_threads(threads);
  EngineOptions o;
  o.dt = dt;
  o.track_energy = false;
  o.force_timestep = true;  // vdW-free variants reuse the paper model's dt
  Engine e(world, laws, o);
  e.run(std::min(200, steps / 5));
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_seconds();
  e.run(steps);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double c = (cpu_seconds() - c0) / threads;
  if (pairs) *pairs = e.neighbours().pair_count();
  const double work = double(steps) * double(world.particles.size());
  return {work / s, work / c};
}

// A reference code's run: `command` prints one line "<tag> {json}" on stdout. Returns that JSON,
// or null (with a message on stderr) if the run failed or printed no such line.
io::json run_reference(const std::string& command, const std::string& tag) {
  FILE* pipe = popen(command.c_str(), "r");
  std::string result;
  if (pipe) {
    char buffer[4096];
    while (std::fgets(buffer, sizeof buffer, pipe)) {
      const std::string line(buffer);
      if (line.rfind(tag + " ", 0) == 0) result = line.substr(tag.size() + 1);
    }
  }
  const int status = pipe ? pclose(pipe) : -1;
  if (status == 0 && !result.empty()) {
    io::json parsed = io::json::parse(result, nullptr, false);
    const auto rate = parsed.is_object() ? parsed.find("particle_steps_per_second") : parsed.end();
    if (rate != parsed.end() && rate->is_number() && rate->get<double>() > 0.0) return parsed;
  }
  std::fprintf(stderr, "run failed (status %d) or printed no valid %s line: %s\n", status, tag.c_str(),
               command.c_str());
  return nullptr;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double rate_of(const io::json& run) { return run["particle_steps_per_second"].get<double>(); }

// One round: the core (paper model with vdW, one thread), then each reference, back to back.
struct Round {
  Rate core;
  io::json yade, liggghts;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fineflow bed throughput benchmark (core vs YADE ViscEl and LIGGGHTS hooke/stiffness)"};
  std::size_t count = 8000;
  int steps = 2000, yade_steps = 1000, liggghts_steps = 2000;
  std::string bed_file, yade_script = std::string(FINEFLOW_SOURCE_DIR) + "/bench/yade_bed.py",
                        liggghts_script = std::string(FINEFLOW_SOURCE_DIR) + "/bench/liggghts_bed.py";
  bool no_yade = false, no_liggghts = false;
  int cpu = 0, rounds = 3;
  app.add_option("--particles", count, "particles in the bed");
  app.add_option("--steps", steps, "timed steps per core run");
  app.add_option("--yade-steps", yade_steps, "timed steps of the YADE run");
  app.add_option("--bed", bed_file, "settled bed snapshot (generated if missing)");
  app.add_option("--yade-script", yade_script, "YADE side of the benchmark");
  app.add_flag("--no-yade", no_yade, "skip YADE");
  app.add_option("--liggghts-steps", liggghts_steps, "timed steps of the LIGGGHTS run");
  app.add_option("--liggghts-script", liggghts_script, "LIGGGHTS side of the benchmark");
  app.add_flag("--no-liggghts", no_liggghts, "skip LIGGGHTS");
  app.add_option("--cpu", cpu, "core the one-thread runs (core, YADE, LIGGGHTS) are pinned to; -1: not pinned")
      ->check(CLI::Range(-1, CPU_SETSIZE - 1));
  app.add_option("--rounds", rounds, "rounds of core, YADE and LIGGGHTS back to back; the ratios are their medians")
      ->check(CLI::Range(1, 100));
  CLI11_PARSE(app, argc, argv);
  if (bed_file.empty()) bed_file = "bench_bed_baseline_" + std::to_string(count) + ".csv";

  model::Laws paper;  // all laws on: the paper model with vdW
  World world = bed_world(count, 2019);
  const double dt = 0.2 * timestep_bound(world, paper).dt_critical;

  if (std::filesystem::exists(bed_file)) {
    const io::Snapshot s = io::read_snapshot(bed_file);
    if (s.particles.size() != count) {
      std::fprintf(stderr, "%s holds %zu particles, not %zu: delete it or pass --bed\n", bed_file.c_str(),
                   s.particles.size(), count);
      return 2;
    }
    for (std::size_t i = 0; i < count; ++i) {
      world.particles.x[i] = s.particles[i].x;
      world.particles.v[i] = s.particles[i].v;
      world.particles.w[i] = s.particles[i].w;
    }
    world.box = PeriodicBox{Vec3(0, 0, 0), Vec3(kLength, kLength, world.box.hi.z()), {false, true, false}};
    std::printf("bed: %s (%zu particles)\n", bed_file.c_str(), count);
  } else {
    std::printf("bed: generating and settling %zu particles (dt = %.3g s); cached in %s\n", count, 2.5 * dt, bed_file.c_str());
    EngineOptions o;
    o.dt = 2.5 * dt;  // 0.5 x bound: stable; the settling path need not be accurate, only the bed
    o.track_energy = false;
    Engine e(world, paper, o);
    double mgd = 0.0;
    for (std::size_t i = 0; i < count; ++i) mgd += world.particles.mass[i] * 9.81 * 2.0 * world.particles.radius[i];
    const double fall_time = std::sqrt(2.0 * world.box.hi.z() / 9.81);
    const auto r = cases::settle(e, 1e-4 * mgd / double(count), fall_time, 0.2);
    std::printf("bed: %s after %lld steps, mean KE %.3g J\n", r.settled ? "settled" : "NOT settled",
                static_cast<long long>(r.steps), r.mean_kinetic_energy);
    World settled = e.world();
    settled.time = 0.0;
    io::write_snapshot(bed_file, {io::snapshot_header(settled, "bed", 0, "core"), io::snapshot_rows(settled)});
    for (const auto& p : io::snapshot_rows(settled)) {
      world.particles.x[p.id] = p.x;
      world.particles.v[p.id] = p.v;
      world.particles.w[p.id] = p.w;
    }
  }

  model::Laws no_vdw = paper;
  no_vdw.adhesion = false;
  std::size_t pairs = 0;
  const Pinning pinning(cpu);
  if (!pinning.pin()) {
    std::fprintf(stderr, "--cpu %d: cannot pin to that core (see nproc); pass another or -1\n", cpu);
    return 2;
  }
  // The reference codes inherit the pinning; each takes SNAPSHOT STEPS DT.
  char dt_text[32];
  std::snprintf(dt_text, sizeof dt_text, "%.17g", dt);
  const auto arguments = [&](int n) {
    return " " + bed_file + " " + std::to_string(n) + " " + dt_text + " 2>/dev/null";
  };
  std::vector<Round> done;
  for (int r = 0; r < rounds; ++r) {
    Round round;
    round.core = run_timed(world, paper, dt, 1, steps, &pairs);
    round.yade =
        no_yade ? nullptr : run_reference("yade -j 1 -n -x " + yade_script + arguments(yade_steps), "YADE_BENCH");
    round.liggghts = no_liggghts ? nullptr
                                 : run_reference("/usr/bin/python3 " + liggghts_script + arguments(liggghts_steps),
                                                 "LIGGGHTS_BENCH");
    std::fprintf(stderr, "round %d of %d done\n", r + 1, rounds);
    done.push_back(round);
  }
  const Rate core1_novdw = run_timed(world, no_vdw, dt, 1, steps, nullptr);
  pinning.release();  // the two-thread run's threads are created now, on every core
  const Rate core2 = run_timed(world, paper, dt, 2, steps, nullptr);
  std::vector<double> core_rates;
  for (const Round& r : done) core_rates.push_back(r.core.wall);
  const double core1 = median(core_rates);

  const io::json prov = io::provenance();
  std::printf("\nbed throughput, %zu particles, %zu list pairs, dt = %.3g s, code %s (%s)\n", count, pairs, dt,
              prov["code_version"].get<std::string>().c_str(), prov["build_type"].get<std::string>().c_str());
  if (cpu >= 0) std::printf("one-thread runs pinned to cpu %d\n", cpu);
  std::printf("  %-5s %14s %14s %14s %10s %10s\n", "round", "core vdW 1 t", "YADE ViscEl", "LIGGGHTS", "core/YADE",
              "core/LIGGGHTS");
  std::vector<double> over_yade, over_liggghts;
  const auto cell = [](const io::json& run) {
    char text[32] = "-";
    if (!run.is_null()) std::snprintf(text, sizeof text, "%.3e", rate_of(run));
    return std::string(text);
  };
  const auto ratio_cell = [](const io::json& run, double core, std::vector<double>& all) {
    char text[32] = "-";
    if (!run.is_null()) {
      all.push_back(core / rate_of(run));
      std::snprintf(text, sizeof text, "%.2f", all.back());
    }
    return std::string(text);
  };
  for (std::size_t r = 0; r < done.size(); ++r) {
    const std::string over_y = ratio_cell(done[r].yade, done[r].core.wall, over_yade);
    const std::string over_l = ratio_cell(done[r].liggghts, done[r].core.wall, over_liggghts);
    std::printf("  %-5zu %14.3e %14s %14s %10s %10s\n", r + 1, done[r].core.wall, cell(done[r].yade).c_str(),
                cell(done[r].liggghts).c_str(), over_y.c_str(), over_l.c_str());
  }
  std::printf("  %-44s %12s %14s\n", "run", "p-steps/s", "per CPU-second");
  std::printf("  %-44s %12.3e %14s  (median of %d rounds)\n", "core, paper model with vdW, 1 thread", core1, "",
              rounds);
  std::printf("  %-44s %12.3e %14.3e  (wall x%.2f of 1 thread)\n", "core, paper model with vdW, 2 threads",
              core2.wall, core2.cpu, core2.wall / core1);
  std::printf("  %-44s %12.3e %14.3e\n", "core, paper model without vdW, 1 thread", core1_novdw.wall, core1_novdw.cpu);
  const auto ratio = [&](const std::vector<double>& all, const char* label) {
    if (!all.empty())
      std::printf("ratio core(paper, vdW, 1 thread) / %s = %.2f (median of %zu rounds, %.2f-%.2f; wall time)\n", label,
                  median(all), all.size(), *std::min_element(all.begin(), all.end()),
                  *std::max_element(all.begin(), all.end()));
  };
  ratio(over_yade, "YADE(ViscEl, 1 thread)");
  ratio(over_liggghts, "LIGGGHTS(1 thread)");
  for (const Round& r : done) {
    if (!r.yade.is_null()) std::printf("YADE run: %s\n", r.yade.dump().c_str());
    if (!r.liggghts.is_null()) std::printf("LIGGGHTS run: %s\n", r.liggghts.dump().c_str());
  }
  return 0;
}
