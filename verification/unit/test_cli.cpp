// The command line end to end: a good case leaves a complete run folder; a bad one a run.json
// with status "failed" and the message, and a non-zero exit.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/io/json_reader.hpp"
#include "core/io/snapshot.hpp"

namespace {

namespace fs = std::filesystem;
using ff::io::json;

int run(const std::string& args) {
  const std::string cmd = std::string(FINEFLOW_BINARY) + " " + args + " > /dev/null 2>&1";
  return WEXITSTATUS(std::system(cmd.c_str()));
}

// Runs fineflow with stdout into `out`.
int run_to(const std::string& args, const fs::path& out) {
  const std::string cmd = std::string(FINEFLOW_BINARY) + " " + args + " > " + out.string() + " 2> /dev/null";
  return WEXITSTATUS(std::system(cmd.c_str()));
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fineflow_cli_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

const char* kScene = R"({
  "case_type": "scene",
  "domain": {"lo": [0, 0, 0], "hi": ["400 um", "400 um", "400 um"], "periodic": [false, true, false]},
  "duration": "0.05 ms", "output": {"interval": "0.02 ms"},
  "particles": [{"radius": "20 um", "position": ["100 um", "100 um", "25 um"]}],
  "walls": [{"type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}]
})";

TEST(Cli, RunWritesACompleteRunFolder) {
  const fs::path dir = scratch("good");
  std::ofstream(dir / "case.json") << kScene;
  ASSERT_EQ(run("run " + (dir / "case.json").string() + " --out " + (dir / "out").string()), 0);
  const json record = json::parse(std::ifstream(dir / "out" / "run.json"));
  EXPECT_EQ(record["status"], "completed");
  for (const char* key : {"code_version", "dirty", "build_type", "compiler", "host", "threads", "case_id",
                          "seed", "steps", "particle_steps_per_second", "wall_seconds"})
    EXPECT_TRUE(record.contains(key)) << key;
  EXPECT_TRUE(fs::exists(dir / "out" / "snapshots" / "final.csv"));
  EXPECT_TRUE(fs::exists(dir / "out" / "snapshots" / "t0000.csv"));
  EXPECT_TRUE(fs::exists(dir / "out" / "series.csv"));
  EXPECT_TRUE(fs::exists(dir / "out" / "vtk" / "run.pvd"));
  // a scene runs exactly its duration: `fineflow case` plans the steps the run takes
  ASSERT_EQ(run_to("case " + (dir / "case.json").string(), dir / "case_out.json"), 0);
  const json info = json::parse(std::ifstream(dir / "case_out.json"));
  EXPECT_EQ(info["planned_steps"].get<std::int64_t>(), record["steps"].get<std::int64_t>());
  EXPECT_EQ(info["planned_steps_by_phase"], (json{{"scene", record["steps"]}}));
  EXPECT_EQ(info["particles"], 1);
  EXPECT_DOUBLE_EQ(info["particle_steps"].get<double>(), record["steps"].get<double>());
}

TEST(Cli, BadCaseLeavesAFailedRunRecord) {
  const fs::path dir = scratch("bad");
  json bad = json::parse(kScene);
  bad["particles"][0]["radius"] = "-3 um";
  std::ofstream(dir / "case.json") << bad.dump();
  EXPECT_NE(run("run " + (dir / "case.json").string() + " --out " + (dir / "out").string()), 0);
  const json record = json::parse(std::ifstream(dir / "out" / "run.json"));
  EXPECT_EQ(record["status"], "failed");
  EXPECT_NE(record["error"].get<std::string>().find("$.particles[0].radius"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out" / "snapshots" / "final.csv"));
}

TEST(Cli, TimestepAndCalibrateCommandsRun) {
  const fs::path dir = scratch("timestep");
  std::ofstream(dir / "case.json") << kScene;
  EXPECT_EQ(run("timestep " + (dir / "case.json").string()), 0);
  EXPECT_EQ(run("calibrate z0 --radius \"10 um\""), 0);
  EXPECT_EQ(run("calibrate radius --z0 \"0.7 nm\""), 0);
  EXPECT_NE(run("calibrate radius --z0 \"0.7 kg\""), 0);
}

// `fineflow case --initial-world` (what yade_cases/run_case.py starts from) exports exactly the
// world `fineflow run` starts from: the same particles, bit for bit, the same walls and dt.
TEST(Cli, CaseExportsTheInitialWorldARunStartsFrom) {
  const fs::path dir = scratch("initial_world");
  std::ofstream(dir / "case.json") << R"({"case_type": "spreading", "scale": "smoke", "seed": 5, "fine_fraction": 0.02,
    "output": {"vtk": false}, "deposition": {"min_time": "0.01 ms", "max_time": "0.02 ms"},
    "spreading": {"stop_after_deposition": true}})";
  const std::string exported = (dir / "initial.csv").string();
  ASSERT_EQ(run_to("case " + (dir / "case.json").string() + " --initial-world " + exported, dir / "case_out.json"), 0);
  ASSERT_EQ(run("run " + (dir / "case.json").string() + " --out " + (dir / "out").string() + " --threads 1"), 0);
  const json info = json::parse(std::ifstream(dir / "case_out.json"));
  const json record = json::parse(std::ifstream(dir / "out" / "run.json"));
  EXPECT_EQ(info["dt"].get<double>(), record["dt"].get<double>());
  EXPECT_GT(info["powder"]["d_max"].get<double>(), 0.0);
  const ff::io::Snapshot a = ff::io::read_snapshot(exported);
  const ff::io::Snapshot b = ff::io::read_snapshot((dir / "out" / "snapshots" / "inserted.csv").string());
  ASSERT_EQ(a.particles.size(), b.particles.size());
  ASSERT_GT(a.particles.size(), 10u);
  EXPECT_EQ(info["initial_world"]["particles"].get<std::size_t>(), a.particles.size());
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    const auto &p = a.particles[i], &q = b.particles[i];
    EXPECT_EQ(p.id, q.id);
    EXPECT_EQ(p.species, q.species);
    EXPECT_EQ(p.radius, q.radius);
    EXPECT_EQ(p.mass, q.mass);
    EXPECT_EQ(p.x, q.x) << "particle " << p.id;
    EXPECT_EQ(p.v, q.v);
  }
  EXPECT_EQ(a.header["walls"], b.header["walls"]);
  EXPECT_EQ(a.header["box"], b.header["box"]);
  const json& walls = info["initial_world"]["walls"];
  ASSERT_EQ(walls.size(), 4u);
  EXPECT_EQ(walls[0]["name"], "bed");
  EXPECT_EQ(walls[0]["adhesion"], true);
  EXPECT_EQ(walls[1]["name"], "blade");
  EXPECT_EQ(walls[1]["adhesion"], false);
  EXPECT_TRUE(walls[1]["motion"]["end"].is_null());
  EXPECT_EQ(info["initial_world"]["species"].size(), 2u);
}

}  // namespace

TEST(Cli, VtkFromSnapshotsEqualsWhatTheRunWrote) {
  // `fineflow vtk` gives YADE's run folders (and core runs made without VTK) ParaView files:
  // rebuilt from the snapshots, they must be the files the run itself wrote.
  const fs::path dir = scratch("vtk_from_snapshots");
  std::ofstream(dir / "case.json") << R"({"case_type": "spreading", "scale": "smoke", "seed": 5, "fine_fraction": 0.02,
    "deposition": {"min_time": "0.01 ms", "max_time": "0.02 ms"}, "spreading": {"stop_after_deposition": true}})";
  ASSERT_EQ(run("run " + (dir / "case.json").string() + " --out " + (dir / "run").string() + " --threads 1"), 0);
  fs::copy(dir / "run", dir / "copy", fs::copy_options::recursive);
  fs::remove_all(dir / "copy" / "vtk");
  ASSERT_EQ(run("vtk " + (dir / "copy").string()), 0);
  auto content = [](const fs::path& f) {
    std::ifstream in(f);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir / "run" / "vtk")) {
    const fs::path rebuilt = dir / "copy" / "vtk" / entry.path().filename();
    ASSERT_TRUE(fs::exists(rebuilt)) << rebuilt;
    EXPECT_EQ(content(entry.path()), content(rebuilt)) << entry.path().filename();
    ++files;
  }
  EXPECT_EQ(files, 5);  // two stages x (particles, walls) + run.pvd
  EXPECT_NE(run("vtk " + (dir / "no_such_run").string()), 0);
}
