// The `fineflow` command: run a case, measure a run folder, print its timestep bound, calibrate z0
// (Eq. 12), the results database.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include "app/db_command.hpp"
#include "core/cases/cases.hpp"
#include "core/cases/case_file.hpp"
#include "core/io/checkpoint.hpp"
#include "core/io/file_write.hpp"
#include "core/io/json_shapes.hpp"
#include "core/io/provenance.hpp"
#include "core/io/run_folder.hpp"
#include "core/io/snapshot.hpp"
#include "core/io/world_export.hpp"
#include "core/measure/run_metrics.hpp"
#include "core/model/calibration.hpp"
#include "core/threads/team.hpp"

namespace {

using namespace ff;

struct CheckpointOptions {
  double interval_seconds = 600.0;
  std::int64_t every_steps = 0;
};

// What `fineflow run CASE --out DIR` may do with DIR: one run per folder. An empty or missing
// DIR gets a fresh run, DIR's own unfinished run of CASE with its checkpoint is continued
// (as --resume DIR), anything else is refused naming what DIR holds and what to do.
enum class OutFolder { fresh, resume, refused };

OutFolder out_folder(const std::string& dir, const std::string& case_id, std::string& refusal) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(dir, ec)) return OutFolder::fresh;
  if (!fs::is_directory(dir, ec)) {
    refusal = "--out " + dir + " is a file, not a run folder; give a new or empty directory";
    return OutFolder::refused;
  }
  std::vector<std::string> entries;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    entries.push_back(it->path().filename().string());
  if (ec) {
    refusal = "--out " + dir + ": cannot list it (" + ec.message() + ")";
    return OutFolder::refused;
  }
  if (entries.empty()) return OutFolder::fresh;
  io::json record;
  try {
    record = io::load_json_file(dir + "/run.json");
  } catch (const std::exception&) {
  }
  const auto text = [&](const char* key) {
    return record.is_object() && record.contains(key) && record[key].is_string() ? record[key].get<std::string>() : "";
  };
  const std::string solver = text("solver"), status = text("status"), id = text("case_id");
  const bool unfinished = fs::exists(dir + "/checkpoint.json", ec) && status != "completed";
  if (!solver.empty() && !status.empty()) {
    if (solver == "core" && unfinished && !case_id.empty() && id == case_id) return OutFolder::resume;
    refusal = "--out " + dir + " holds a " + status + " " + solver + " run of " +
              (id.empty() ? "an unknown case" : id == case_id ? "this case" : "case " + id) +
              (unfinished ? " with a checkpoint" : "") + "; a run folder holds one run: ";
    if (unfinished && solver == "core")
      refusal += "continue that run with `fineflow run --resume " + dir + "`, or give a new folder";
    else if (unfinished)
      refusal += "continue that run with `yade -n -x yade_cases/run_case.py --resume " + dir + "`, or give a new folder";
    else
      refusal += "give a new folder (or remove " + dir + " to run there again)";
    return OutFolder::refused;
  }
  std::sort(entries.begin(), entries.end());
  std::string listed;
  for (std::size_t k = 0; k < entries.size() && k < 3; ++k) listed += (k ? ", " : "") + entries[k];
  if (entries.size() > 3) listed += ", ...";
  refusal = "--out " + dir + " is not empty (" + std::to_string(entries.size()) + " entries: " + listed +
            ") and holds no run; a run folder holds one run: give a new or empty folder";
  return OutFolder::refused;
}

int run_command(std::string case_path, std::string out_dir, int threads, std::string resume_dir,
                const CheckpointOptions& checkpoints) {
  if (threads > 0) set_threads(threads);
  std::optional<cases::CaseFile> loaded;
  if (resume_dir.empty()) {
    // the folder is checked before anything is written to it; the case first, for its id
    std::string case_error;
    try {
      loaded = cases::load_case(case_path);
    } catch (const std::exception& e) {
      case_error = e.what();
    }
    std::string refusal;
    const OutFolder use = out_folder(out_dir, loaded ? loaded->case_id : "", refusal);
    if (use == OutFolder::refused) {
      if (!case_error.empty()) std::fprintf(stderr, "fineflow run: error: %s\n", case_error.c_str());
      std::fprintf(stderr, "fineflow run: error: %s\n", refusal.c_str());
      return 2;
    }
    if (use == OutFolder::resume) {
      std::fprintf(stderr, "fineflow run: %s holds this case's unfinished run and its checkpoint: continuing it "
                   "(as fineflow run --resume %s)\n", out_dir.c_str(), out_dir.c_str());
      resume_dir = out_dir;
      loaded.reset();  // read from the run folder, as --resume reads it
    } else if (!case_error.empty()) {
      std::fprintf(stderr, "fineflow run: error: %s\n", case_error.c_str());
      std::error_code ec;
      std::filesystem::create_directories(out_dir, ec);
      if (!ec) io::RunRecord(out_dir, {{"case_file", case_path}}, false).fail(case_error);
      return 2;
    }
  }
  const bool resuming = !resume_dir.empty();
  if (resuming) {
    out_dir = resume_dir;
    case_path = resume_dir + "/case.json";
    if (!std::filesystem::is_directory(out_dir)) {
      std::fprintf(stderr, "fineflow run: error: --resume %s is not a run folder\n", out_dir.c_str());
      return 2;
    }
  }
  const std::string checkpoint_file = out_dir + "/checkpoint.json";
  std::optional<io::Checkpoint> checkpoint;
  io::json initial = {{"case_file", case_path}};
  try {
    if (!loaded) loaded = cases::load_case(case_path);
    if (resuming && cases::supports_checkpoints(*loaded)) {
      if (!std::filesystem::exists(checkpoint_file))
        throw io::InputError(checkpoint_file, "no checkpoint to resume from (run the case again)");
      checkpoint = io::read_checkpoint(checkpoint_file, loaded->case_id, cases::initial_world(*loaded));
      initial = checkpoint->record;  // with its start and the segments run so far
      initial["resumed_from_step"] = checkpoint->engine.steps;
    } else if (resuming) {
      std::fprintf(stderr, "fineflow run: %s cases write no checkpoints; running it again from the start\n",
                   loaded->case_type.c_str());
    }
    std::filesystem::create_directories(out_dir);
  } catch (const std::exception& e) {
    // a bad checkpoint: refuse before touching what the run folder already holds
    std::fprintf(stderr, "fineflow run: error: %s\n", e.what());
    return 2;
  }
  std::optional<io::RunRecord> record;
  try {
    record.emplace(out_dir, initial);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fineflow run: error: %s; the run does not start\n", e.what());
    return 2;
  }
  std::string error;
  try {
    const cases::CaseFile& c = *loaded;
    record->data()["case_id"] = c.case_id;
    record->data()["case_type"] = c.case_type;
    record->data()["seed"] = c.canonical.value("seed", 0);
    if (!resuming) io::write_atomically(out_dir + "/case.json", c.canonical.dump(2) + '\n', "case.json");
    record->write();
    io::Checkpointer checkpointer(cases::supports_checkpoints(c) ? checkpoint_file : "", c.case_id,
                                  checkpoints.interval_seconds, checkpoints.every_steps);
    cases::RunControl control{&checkpointer, checkpoint ? &*checkpoint : nullptr};
    std::optional<io::RunFolder> folder;
    const cases::OutputSpec& output = c.common().output;
    if (checkpoint) folder.emplace(out_dir, output.vtk, checkpoint->engine.steps, checkpoint->stages, output.contacts);
    else folder.emplace(out_dir, output.vtk, output.contacts);
    // refusals at a JSON path of the case (the timestep bound, overlaps) name the case file
    const cases::RunSummary summary =
        cases::in_case_file(case_path, [&] { return cases::run_case(c, *folder, *record, control); });
    record->data()["steps"] = summary.steps;
    record->data()["simulated_time"] = summary.simulated_time;
    record->data()["stages"] = summary.stages;
    io::RunSegment segment = summary.segment;
    segment.checkpoints_written = checkpointer.written();
    if (!record->complete(segment)) return 2;  // said on stderr
    // the run is complete; its result is the run folder
    std::error_code ec;
    std::filesystem::remove(checkpoint_file, ec);
    if (ec)
      std::fprintf(stderr, "fineflow run: warning: cannot remove %s (%s); the run is complete all the same\n",
                   checkpoint_file.c_str(), ec.message().c_str());
    std::printf("fineflow run: %s case %s completed: %lld steps, %.4g s simulated, %.3g particle-steps/s\n"
                "  stages (%zu): ",
                c.case_type.c_str(), c.case_id.c_str(), static_cast<long long>(summary.steps),
                summary.simulated_time, record->data()["particle_steps_per_second"].get<double>(), summary.stages.size());
    for (const auto& stage : summary.stages) std::printf("%s ", stage.c_str());
    std::printf("\n  snapshots in %s/snapshots", out_dir.c_str());
    if (output.vtk) std::printf(", ParaView %s/vtk/run.pvd", out_dir.c_str());
    if (output.contacts) std::printf(", contacts %s/vtk/contacts.pvd", out_dir.c_str());
    std::printf(", run record %s/run.json\n  metrics: fineflow metrics %s\n", out_dir.c_str(), out_dir.c_str());
    return 0;
  } catch (const std::exception& e) {
    error = e.what();
  } catch (...) {
    error = "an unknown error";
  }
  std::fprintf(stderr, "fineflow run: error: %s\n", error.c_str());
  record->fail(error);
  return 2;
}

int timestep_command(const std::string& case_path) {
  const cases::CaseFile c = cases::load_case(case_path);
  const World world = cases::initial_world(c);
  const cases::CommonSpec& common = c.common();
  const model::TimestepBound b = ff::timestep_bound(world, common.laws);
  std::printf("timestep bound (Eq. 13, dt_c = 2/omega) per mode:\n");
  for (const auto& m : b.modes)
    std::printf("  %-26s omega = %.4e rad/s  dt_c = %.4e s  (%s)\n", m.mode.c_str(), m.omega,
                m.dt_critical, m.where.c_str());
  const EngineOptions o = cases::engine_options(common, b);
  std::printf("bound: dt_c = %.4e s (%s)\n", b.dt_critical, b.controlling.c_str());
  if (common.timestep.dt)
    std::printf("dt used: %.4e s (explicit, %.3f x bound)%s\n", o.dt, o.dt / b.dt_critical,
                o.dt > b.dt_critical ? (common.timestep.force ? " ABOVE THE BOUND (forced)" : " ABOVE THE BOUND: the run will refuse it") : "");
  else
    std::printf("dt used: %.4e s (safety %.3g x bound)\n", o.dt, common.timestep.safety);
  return ff::timestep_refusal(o.dt, b, common.timestep.force).empty() ? 0 : 3;
}

// ParaView files of a run folder from its snapshots (a YADE run, or a core run made without
// VTK): vtk/<stage>.vtp and vtk/<stage>_walls.vtp per stage of run.json, and vtk/run.pvd.
int vtk_command(const std::string& run_dir) {
  try {
    const io::json run = io::load_json_file(run_dir + "/run.json");
    if (!run.contains("stages") || !run["stages"].is_array())
      throw io::InputError(run_dir + "/run.json", "no 'stages' list: the run wrote no snapshot");
    std::filesystem::create_directories(run_dir + "/vtk");
    io::PvdCollection pvd(run_dir + "/vtk/run.pvd");
    for (const auto& entry : run["stages"]) {
      const std::string stage = entry.get<std::string>();
      const std::string file = run_dir + "/snapshots/" + stage + ".csv";
      const World world = io::snapshot_world(io::read_snapshot(file), file);
      io::write_particles_vtp(run_dir + "/vtk/" + stage + ".vtp", world);
      io::write_walls_vtp(run_dir + "/vtk/" + stage + "_walls.vtp", world);
      pvd.add(world.time, 0, stage + ".vtp");
      pvd.add(world.time, 1, stage + "_walls.vtp");
    }
    pvd.write();
    std::printf("fineflow vtk: %zu stages written to %s/vtk\n", run["stages"].size(), run_dir.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fineflow vtk: error: %s\n", e.what());
    return 2;
  }
}

int metrics_command(const std::string& run_dir, const std::string& out_file) {
  try {
    const io::json doc = measure::write_run_metrics(run_dir, out_file);
    std::printf("fineflow metrics: %zu metrics and %zu series of %zu stages written to %s\n", doc["metrics"].size(),
                doc["series"].size(), doc["stages"].size(),
                (out_file.empty() ? run_dir + "/metrics.json" : out_file).c_str());
    if (!doc["missing_stages"].empty()) std::printf("  stages without a snapshot: %s\n", doc["missing_stages"].dump().c_str());
    std::fputs(measure::headline_text(measure::folder_case(run_dir), doc).c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fineflow metrics: error: %s\n", e.what());
    return 2;
  }
}

// The validated case for other solvers (yade_cases/run_case.py): one JSON object on stdout with
// the canonical case, its id, the dt a run uses (the bound of the case's initial world) and, for
// the powder cases, the diameters the runners derive lengths from, so no other code
// re-implements validation or generation. With `initial_world_file`, the world a run starts from
// (particles generated and placed) is written there as a snapshot (stage `initial`) and the
// rest of it (materials, mixed materials, walls' materials, vdW flags and motion) goes into
// `initial_world`; with `coefficients_file`, every contact's coefficients are written there.
int case_command(const std::string& case_path, const std::string& initial_world_file,
                 const std::string& coefficients_file) {
  const cases::CaseFile c = cases::load_case(case_path);
  io::json out = {{"case_id", c.case_id}, {"case_type", c.case_type}, {"canonical", c.canonical},
              {"code_version", io::code_version()}};
  const cases::CommonSpec& common = c.common();
  // every check a run makes before its first step, by the functions the run uses
  const World world = cases::in_case_file(case_path, [&] { return cases::initial_world(c); });
  const Engine engine = cases::in_case_file(case_path, [&] { return cases::first_engine(c, world); });
  out["dt"] = engine.dt();
  out["dt_critical"] = engine.bound().dt_critical;
  const cases::PlannedSteps plan = cases::planned_steps(c, world, engine.dt());
  out["particles"] = world.particles.size();
  out["planned_steps"] = plan.total();
  out["planned_steps_by_phase"] = io::json::object();
  for (const auto& [phase, steps] : plan.phases) out["planned_steps_by_phase"][phase] = steps;
  out["particle_steps"] = plan.particle_steps;
  if (const cases::PowderSpec* powder = cases::powder(c)) out["powder"] = {{"d50", powder->d50}, {"d_max", powder->d_max}};
  if (!initial_world_file.empty()) {
    io::write_snapshot(initial_world_file, {io::snapshot_header(world, "initial", 0, "core"), io::snapshot_rows(world)});
    out["initial_world"] = io::world_json(world, common.laws.profile);
    out["initial_world"]["file"] = initial_world_file;
  }
  if (!coefficients_file.empty()) {
    try {
      io::write_contact_coefficients(coefficients_file, world, common.laws.profile);
    } catch (const std::runtime_error& e) {
      throw std::invalid_argument(std::string("--contact-coefficients: ") + e.what());
    }
    out["contact_coefficients"] = coefficients_file;
  }
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

double quantity(const std::string& text, io::Dimension d, const char* option) {
  try {
    return io::parse_quantity(text, d);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string(option) + ": " + e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fineflow: DEM study system for fine metal powders (Ma et al. 2019)"};
  app.require_subcommand(1);
  // the program, its code version as run.json records it (git describe with a dirty flag, at
  // build time) and its build, as the run's provenance gives them
  const auto built = io::provenance();
  app.set_version_flag("--version", "fineflow " + io::code_version() + " (" + built["build_type"].get<std::string>() +
                                        " build, " + built["compiler"].get<std::string>() + ", commit " +
                                        built["commit"].get<std::string>() + ")");

  std::string case_path, out_dir;
  int threads = 0;
  auto* run = app.add_subcommand("run", "run a case file into a run folder");
  std::string resume_dir;
  CheckpointOptions checkpoints;
  auto* case_option = run->add_option("case", case_path, "case file (JSON)");
  auto* out_option = run->add_option("--out", out_dir, "run folder to write");
  auto* resume_option = run->add_option("--resume", resume_dir, "continue the run in this folder from its checkpoint");
  resume_option->excludes(case_option)->excludes(out_option);
  run->add_option("--checkpoint-interval", checkpoints.interval_seconds,
                  "wall-clock seconds between checkpoints (default 600; 0 = none by time)")->check(CLI::NonNegativeNumber);
  run->add_option("--checkpoint-every-steps", checkpoints.every_steps,
                  "also checkpoint every N steps (tests)")->check(CLI::NonNegativeNumber);
  run->add_option("--threads", threads, "threads (default: the engine picks from the work, at most the cores or OMP_NUM_THREADS)")->check(CLI::PositiveNumber);

  auto* timestep = app.add_subcommand("timestep", "print the timestep bound per mode and the dt a case uses");
  timestep->add_option("case", case_path, "case file (JSON)")->required();

  std::string run_dir, metrics_out;
  auto* metrics = app.add_subcommand("metrics", "measure a run folder's snapshots into metrics.json (docs/metrics.md)");
  metrics->add_option("run_dir", run_dir, "run folder (case.json, run.json, snapshots/)")->required();
  metrics->add_option("--out", metrics_out, "file to write (default RUN_DIR/metrics.json)");
  auto* vtk = app.add_subcommand("vtk", "write a run folder's ParaView files (vtk/) from its snapshots");
  vtk->add_option("run_dir", run_dir, "run folder (run.json, snapshots/)")->required();
  auto* case_cmd = app.add_subcommand("case", "validate a case file; print its canonical form, case id and dt as JSON");
  case_cmd->add_option("case", case_path, "case file (JSON)")->required();
  std::string initial_world_file;
  case_cmd->add_option("--initial-world", initial_world_file,
                       "write the world the case starts from (generated particles, walls) to this snapshot file");
  std::string coefficients_file;
  case_cmd->add_option("--contact-coefficients", coefficients_file,
                       "write every particle pair's and particle-wall pair's contact coefficients to this CSV file");

  std::string radius = "10 um", z0 = "0.7 nm", hamaker = "1.6e-19 J", density = "5500", gravity = "9.81";
  auto* calibrate = app.add_subcommand("calibrate", "Eq. 12: cut-off z0 from the adhering radius, and back");
  calibrate->require_subcommand(1);
  auto* cz0 = calibrate->add_subcommand("z0", "z0 from a critical radius (Eq. 12)");
  cz0->add_option("--radius", radius, "critical radius, e.g. \"10 um\"")->required();
  auto* cr = calibrate->add_subcommand("radius", "critical radius from z0 (inverse of Eq. 12)");
  cr->add_option("--z0", z0, "cut-off distance, e.g. \"0.7 nm\"")->required();
  for (auto* sub : {cz0, cr}) {
    sub->add_option("--hamaker", hamaker, "Hamaker coefficient (default 1.6e-19 J)");
    sub->add_option("--density", density, "particle density (default 5500 kg/m^3)");
    sub->add_option("--gravity", gravity, "gravity (default 9.81 m/s^2)");
  }

  const ff::app::DbCommand db(app);

  CLI11_PARSE(app, argc, argv);
  if (db.chosen()) return db.run();
  try {
    if (*run) {
      if (resume_dir.empty() && (case_path.empty() || out_dir.empty()))
        throw std::invalid_argument("run: give CASE and --out DIR, or --resume DIR");
      return run_command(case_path, out_dir, threads, resume_dir, checkpoints);
    }
    if (*timestep) return timestep_command(case_path);
    if (*metrics) return metrics_command(run_dir, metrics_out);
    if (*vtk) return vtk_command(run_dir);
    if (*case_cmd) return case_command(case_path, initial_world_file, coefficients_file);
    const double a = quantity(hamaker, io::Dimension::Energy, "--hamaker");
    const double rho = quantity(density, io::Dimension::Density, "--density");
    const double g = quantity(gravity, io::Dimension::Acceleration, "--gravity");
    if (*cz0) {
      const double r = quantity(radius, io::Dimension::Length, "--radius");
      std::printf("Eq. 12: z0 <= 3 A r / (4 pi rho g r^4 + 8 A) = %.6g nm  (r = %g um, A = %g J, rho = %g kg/m^3, g = %g m/s^2)\n",
                  model::cutoff_from_radius(r, a, rho, g) * 1e9, r * 1e6, a, rho, g);
    } else {
      const double z = quantity(z0, io::Dimension::Length, "--z0");
      std::printf("inverse of Eq. 12: critical radius = %.6g um  (z0 = %g nm, A = %g J, rho = %g kg/m^3, g = %g m/s^2)\n",
                  model::critical_radius_from_cutoff(z, a, rho, g) * 1e6, z * 1e9, a, rho, g);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fineflow: error: %s\n", e.what());
    return 2;
  }
}
