// The command line end to end: a good case leaves a complete run folder; a bad one a run.json
// with status "failed" and the message, and a non-zero exit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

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
  for (const char* key : {"code_version", "dirty", "build_type", "compiler", "host", "threads", "threads_requested", "case_id",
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

// Runs fineflow with stderr into `err`.
int run_err(const std::string& args, const fs::path& err) {
  const std::string cmd = std::string(FINEFLOW_BINARY) + " " + args + " > /dev/null 2> " + err.string();
  return WEXITSTATUS(std::system(cmd.c_str()));
}

std::string text_of(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// `fineflow case` makes every check `fineflow run` makes before its first step, by the same
// functions: what one refuses, the other refuses with the same message, naming the file and path.
TEST(Cli, CaseRefusesWhatRunRefusesBeforeItsFirstStep) {
  const fs::path dir = scratch("one_validation");
  json overlapping = json::parse(kScene);
  overlapping["particles"].push_back({{"radius", "20 um"}, {"position", {"130 um", "100 um", "25 um"}}});
  json too_long = json::parse(kScene);
  too_long["timestep"] = {{"dt", "1 ms"}};
  const std::pair<json, std::string> refused[] = {
      {overlapping, ": $.particles[0]: overlaps $.particles[1] by 1e-05 m"},
      {too_long, ": $.timestep.dt: "}};
  int k = 0;
  for (const auto& [doc, words] : refused) {
    const fs::path file = dir / ("case" + std::to_string(k) + ".json");
    std::ofstream(file) << doc.dump();
    EXPECT_EQ(run_err("case " + file.string(), dir / "case_err"), 2);
    const std::string said = text_of(dir / "case_err");
    EXPECT_NE(said.find(file.string() + words), std::string::npos) << said;
    const fs::path out = dir / ("out" + std::to_string(k++));
    EXPECT_EQ(run("run " + file.string() + " --out " + out.string()), 2);
    const json record = json::parse(std::ifstream(out / "run.json"));
    EXPECT_EQ(record["status"], "failed");
    const std::string error = record["error"];
    EXPECT_NE(error.find(file.string() + words), std::string::npos) << error;
    EXPECT_NE(said.find(error), std::string::npos) << "the same message: " << said << " / " << error;
  }
}

TEST(Cli, OutNamingAFileIsRefusedNamingTheOption) {
  const fs::path dir = scratch("out_file");
  std::ofstream(dir / "case.json") << kScene;
  std::ofstream(dir / "taken") << "not a run folder\n";
  EXPECT_EQ(run_err("run " + (dir / "case.json").string() + " --out " + (dir / "taken").string(), dir / "err"), 2);
  const std::string err = text_of(dir / "err");
  EXPECT_NE(err.find("--out"), std::string::npos) << err;
  EXPECT_NE(err.find("is a file"), std::string::npos) << err;
  EXPECT_EQ(text_of(dir / "taken"), "not a run folder\n") << "the file is left as it was";
}

TEST(Cli, VersionPrintsTheProgramTheCodeVersionOfRunJsonAndTheBuild) {
  const fs::path dir = scratch("version");
  std::ofstream(dir / "case.json") << kScene;
  ASSERT_EQ(run_to("--version", dir / "version"), 0);
  ASSERT_EQ(run("run " + (dir / "case.json").string() + " --out " + (dir / "out").string()), 0);
  const json record = json::parse(std::ifstream(dir / "out" / "run.json"));
  EXPECT_EQ(text_of(dir / "version"), "fineflow " + record["code_version"].get<std::string>() + " (" +
                                          record["build_type"].get<std::string>() + " build, " +
                                          record["compiler"].get<std::string>() + ", commit " +
                                          record["commit"].get<std::string>() + ")\n");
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

// `fineflow case --contact-coefficients` gives other solvers every contact's coefficients (the
// YADE paper profile, the LIGGGHTS benchmark): checked against Eq. 1-7 and Eq. 5 written out
// here for two particles of the default material and a plane.
TEST(Cli, CaseExportsEveryContactsCoefficients) {
  const fs::path dir = scratch("coefficients");
  std::ofstream(dir / "case.json") << R"({"case_type": "scene", "duration": "1 us", "output": {"vtk": false},
    "domain": {"lo": [-1e-3, -1e-3, -1e-3], "hi": [1e-3, 1e-3, 1e-3]},
    "walls": [{"name": "floor", "type": "plane", "point": [0, 0, -5e-4], "normal": [0, 0, 1]}],
    "particles": [{"radius": "10 um", "position": [-1e-4, 0, 0]}, {"radius": "30 um", "position": [1e-4, 0, 0]}]})";
  const std::string table = (dir / "coefficients.csv").string();
  ASSERT_EQ(run_to("case " + (dir / "case.json").string() + " --initial-world " + (dir / "w.csv").string() +
                       " --contact-coefficients " + table,
                   dir / "case_out.json"),
            0);
  const json info = json::parse(std::ifstream(dir / "case_out.json"));
  EXPECT_EQ(info["contact_coefficients"], table);
  std::ifstream in(table);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "# fineflow-contact-coefficients {\"format\":\"fineflow-contact-coefficients\",\"version\":1}");
  std::getline(in, line);
  EXPECT_EQ(line, "i,j,wall,kn,ks,eta_n,eta_s,kr,friction,rolling_friction,req,hamaker,z0,vdw_range");
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
    ASSERT_EQ(row.size(), 14u) << line;
    rows.push_back(row);
  }
  ASSERT_EQ(rows.size(), 3u);  // particle 0 with 1, particle 0 with the floor, particle 1 with the floor
  const double pi = std::acos(-1.0), e = 0.6, E = 10e6, ra = 10e-6, rb = 30e-6, rho = 5500.0;
  const double beta = -std::log(e) / std::sqrt(std::log(e) * std::log(e) + pi * pi);
  const double ma = 4.0 / 3.0 * pi * ra * ra * ra * rho, mb = 4.0 / 3.0 * pi * rb * rb * rb * rho;
  auto check = [&](const std::vector<double>& r, double kn, double mc, double req) {
    const double ks = kn / 2.0;
    EXPECT_NEAR(r[3] / kn, 1.0, 1e-14);
    EXPECT_NEAR(r[4] / ks, 1.0, 1e-14);
    EXPECT_NEAR(r[5] / (2 * beta * std::sqrt(mc * kn)), 1.0, 1e-12);
    EXPECT_NEAR(r[6] / (2 * beta * std::sqrt(mc * ks)), 1.0, 1e-12);
    EXPECT_NEAR(r[7] / (ks * req * req), 1.0, 1e-12);
    EXPECT_EQ(r[8], 0.35);
    EXPECT_EQ(r[9], 0.2);
    EXPECT_NEAR(r[10] / req, 1.0, 1e-14);
    EXPECT_EQ(r[11], 1.6e-19);
    EXPECT_EQ(r[12], 0.7e-9);
    EXPECT_NEAR(r[13] / (req / 4), 1.0, 1e-14);
  };
  EXPECT_EQ(rows[0][0], 0);
  EXPECT_EQ(rows[0][1], 1);
  EXPECT_EQ(rows[0][2], -1);
  check(rows[0], 2 * E * (ra + rb), ma * mb / (ma + mb), ra * rb / (ra + rb));
  EXPECT_EQ(rows[1][0], 0);
  EXPECT_EQ(rows[1][1], -1);
  EXPECT_EQ(rows[1][2], 0);
  check(rows[1], 4 * E * ra, ma, ra);
  EXPECT_EQ(rows[2][0], 1);
  EXPECT_EQ(rows[2][2], 0);
  check(rows[2], 4 * E * rb, mb, rb);
  // the mixed material beside the world: Eq. 5's beta of the default restitution
  const json& mixed = info["initial_world"]["mixed_materials"];
  ASSERT_EQ(mixed.size(), 1u);
  EXPECT_NEAR(mixed[0][0]["beta"].get<double>(), beta, 1e-15);
  EXPECT_NEAR(info["initial_world"]["wall_mixed_materials"][0][0]["modulus"].get<double>(), E, 1e-6);
}


// docs/case_files.md, "Refusals": one bad input of each class its table lists, refused by
// `fineflow case` and by `fineflow run` (in its run.json) with the message the table gives. A
// class the table lists without an input here, or an input of a class it does not list, fails.
std::map<std::string, std::string> refusal_table() {
  std::ifstream in(fs::path(FINEFLOW_SOURCE_DIR) / "docs" / "case_files.md");
  std::map<std::string, std::string> rows;
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) inside = line == "## Refusals";
    if (!inside || line.rfind("| ", 0) != 0 || line.rfind("| class ", 0) == 0) continue;
    const auto bar = line.find(" | ");
    const auto open = line.find('`', bar), close = line.find('`', open + 1);
    if (bar == std::string::npos || open == std::string::npos || close == std::string::npos) continue;
    rows[line.substr(2, bar - 2)] = line.substr(open + 1, close - open - 1);
  }
  return rows;
}

// Whether `message` says what `example` says: its parts between placeholders (<i>, and a
// trailing "..." for what follows) in order.
bool says(const std::string& message, const std::string& example) {
  std::vector<std::string> parts;
  std::string rest = example;
  if (rest.size() >= 3 && rest.compare(rest.size() - 3, 3, "...") == 0) rest.resize(rest.size() - 3);
  while (!rest.empty() && rest.back() == ' ') rest.pop_back();
  for (std::size_t at; (at = rest.find('<')) != std::string::npos;) {
    parts.push_back(rest.substr(0, at));
    const auto end = rest.find('>', at);
    rest = end == std::string::npos ? "" : rest.substr(end + 1);
  }
  parts.push_back(rest);
  std::size_t from = 0;
  for (const std::string& part : parts) {
    const auto at = message.find(part, from);
    if (at == std::string::npos) return false;
    from = at + part.size();
  }
  return true;
}

TEST(Cli, EveryClassOfBadInputIsRefusedAsTheCaseFileDocsSay) {
  const fs::path dir = scratch("refusals");
  const json scene = json::parse(kScene);
  const auto with = [&](const std::function<void(json&)>& change) {
    json d = scene;
    change(d);
    return d.dump(2);
  };
  const std::string two = with([](json& d) {
    d["particles"].push_back({{"radius", "20 um"}, {"position", {"200 um", "100 um", "25 um"}}});
  });
  std::string duplicate = two;
  const std::string second = "\"radius\": \"20 um\"";
  const auto at = duplicate.rfind(second);
  duplicate.replace(at, second.size(), second + ", \"radius\": \"21 um\"");
  // class -> the case file's text (no text: the file does not exist)
  const std::map<std::string, std::optional<std::string>> inputs = {
      {"file missing or unreadable", std::nullopt},
      {"not JSON (line and column)", "{\n  \"case_type\": \"scene\",\n  \"seed\": 1,\n}\n"},
      {"not UTF-8 (line and column)", "{\"case_type\": \"scene\",\n \"name\": \"gegl\xfcht\"}"},
      {"a key twice in one object", duplicate},
      {"unknown key", with([](json& d) { d["particles"][0]["radios"] = "20 um"; })},
      {"missing field", with([](json& d) { d.erase("duration"); })},
      {"wrong type", with([](json& d) { d["particles"][0]["radius"] = true; })},
      {"wrong unit", with([](json& d) { d["duration"] = "3 um"; })},
      {"a string without its unit", with([](json& d) { d["particles"][0]["radius"] = "0.00002"; })},
      {"value out of range", with([](json& d) { d["materials"] = {{"steel", {{"restitution", 1.2}}}}; })},
      {"value not allowed", with([](json& d) { d["case_type"] = "spreding"; })},
      {"inconsistent values", with([](json& d) { d["timestep"] = {{"dt", "10 ns"}, {"safety", 0.1}}; })},
      {"particle outside the domain",
       with([](json& d) { d["particles"][0]["position"] = {"100 um", "100 um", "450 um"}; })},
      {"overlapping particles (before the first step)", with([](json& d) {
         d["particles"].push_back({{"radius", "20 um"}, {"position", {"130 um", "100 um", "25 um"}}});
       })},
      {"dt above the stability bound (before the first step)",
       with([](json& d) { d["timestep"] = {{"dt", "1 ms"}}; })},
  };
  // the allowed ranges of deposition.insertion_fraction and tapoff.coverage leave room for every
  // particle, so no case file reaches this class: CaseFile.AFailedWorldGenerationIsRefusedAtTheKey-
  // ThatDecidesIt tests its message
  const std::string guarded = "a generated world that cannot be built";
  const auto table = refusal_table();
  ASSERT_GE(table.size(), 10u) << "docs/case_files.md has no \"Refusals\" table";
  for (const auto& [cls, example] : table)
    EXPECT_TRUE(inputs.count(cls) || cls == guarded) << "no bad input of class: " << cls;
  int k = 0;
  for (const auto& [cls, text] : inputs) {
    if (!table.count(cls)) {
      ADD_FAILURE() << "docs/case_files.md does not list the class: " << cls;
      continue;
    }
    const std::string example = table.at(cls);
    const fs::path folder = dir / std::to_string(k++);
    fs::create_directories(folder);
    const fs::path file = folder / "case.json";
    if (text) std::ofstream(file, std::ios::binary) << *text;
    EXPECT_EQ(run_err("case " + file.string(), folder / "case_err"), 2) << cls;
    const std::string said = text_of(folder / "case_err");
    EXPECT_TRUE(says(said, example)) << cls << "\n  fineflow case said: " << said << "\n  the docs say: " << example;
    EXPECT_NE(said.find(file.string()), std::string::npos) << cls << ": the file is named: " << said;
    EXPECT_EQ(run("run " + file.string() + " --out " + (folder / "out").string()), 2) << cls;
    const json record = json::parse(std::ifstream(folder / "out" / "run.json"));
    EXPECT_EQ(record["status"], "failed") << cls;
    const std::string error = record["error"].is_string() ? record["error"].get<std::string>() : "";
    EXPECT_TRUE(!error.empty() && said.find(error) != std::string::npos)
        << cls << ": run.json's error is the message of fineflow case: " << error << " / " << said;
  }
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
