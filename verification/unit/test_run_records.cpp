// `fineflow run` and its run folder: one run per folder, a run record that always ends in a
// final status whichever write fails (FINEFLOW_FAIL_WRITE, core/io/file_write.hpp), a resumed
// run's totals over its segments, and `fineflow metrics` on the stages run.json lists only.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "core/io/json_reader.hpp"

namespace {

namespace fs = std::filesystem;
using ff::io::json;

struct Result {
  int status;
  std::string out, err;
};

std::string text_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Runs fineflow in `dir` with `env` (e.g. "FINEFLOW_FAIL_WRITE=snapshot") before it.
Result run(const fs::path& dir, const std::string& args, const std::string& env = "") {
  const std::string cmd = (env.empty() ? "" : "env " + env + " ") + std::string(FINEFLOW_BINARY) + " " + args +
                          " > " + (dir / "stdout").string() + " 2> " + (dir / "stderr").string();
  const int status = WEXITSTATUS(std::system(cmd.c_str()));
  return {status, text_of(dir / "stdout"), text_of(dir / "stderr")};
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fineflow_records_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

json record_of(const fs::path& run_dir) { return json::parse(std::ifstream(run_dir / "run.json")); }

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// stages t0000, t0001 and final
const char* kScene = R"({
  "case_type": "scene",
  "domain": {"lo": [0, 0, 0], "hi": ["400 um", "400 um", "400 um"], "periodic": [false, true, false]},
  "duration": "0.05 ms", "output": {"interval": "0.03 ms"},
  "particles": [{"radius": "20 um", "position": ["100 um", "100 um", "25 um"]}],
  "walls": [{"type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}]
})";

// A short run that writes checkpoints (the deposition of a smoke pile, cut short): stages
// inserted and deposited, a checkpoint at the first list rebuild after every 100 steps.
const char* kPile = R"({"case_type": "spreading", "scale": "smoke", "seed": 5, "fine_fraction": 0.02,
  "output": {"vtk": false}, "deposition": {"min_time": "1 ms", "max_time": "2 ms"},
  "spreading": {"stop_after_deposition": true}})";
const std::string kCheckpoints = " --threads 1 --checkpoint-interval 0 --checkpoint-every-steps 100";

fs::path write_case(const fs::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name) << text;
  return dir / name;
}

bool fault_injection() {
#ifdef FINEFLOW_FAULT_INJECTION
  return true;
#else
  return false;
#endif
}

TEST(RunFolder, EmptyOrMissingFolderIsTaken) {
  const fs::path dir = scratch("empty");
  const fs::path c = write_case(dir, "case.json", kScene);
  fs::create_directories(dir / "empty");
  EXPECT_EQ(run(dir, "run " + c.string() + " --out " + (dir / "empty").string()).status, 0);
  EXPECT_EQ(record_of(dir / "empty")["status"], "completed");
  EXPECT_EQ(run(dir, "run " + c.string() + " --out " + (dir / "missing" / "deeper").string()).status, 0);
  EXPECT_EQ(record_of(dir / "missing" / "deeper")["status"], "completed");
}

TEST(RunFolder, FolderWithAnotherRunOrAnythingElseIsRefusedUntouched) {
  const fs::path dir = scratch("taken");
  const fs::path a = write_case(dir, "a.json", kScene);
  json other = json::parse(kScene);
  other["seed"] = 2;
  const fs::path b = write_case(dir, "b.json", other.dump());
  const fs::path out = dir / "out";
  ASSERT_EQ(run(dir, "run " + a.string() + " --out " + out.string()).status, 0);
  const std::string id = record_of(out)["case_id"];
  const std::string before = text_of(out / "run.json");

  // another case: refused naming what the folder holds and what to do; nothing is written
  Result r = run(dir, "run " + b.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "--out " + out.string() + " holds a completed core run of case " + id)) << r.err;
  EXPECT_TRUE(contains(r.err, "give a new folder")) << r.err;
  EXPECT_EQ(text_of(out / "run.json"), before);
  EXPECT_FALSE(fs::exists(out / "checkpoint.json"));

  // the same case again: its run is complete, so refused too
  r = run(dir, "run " + a.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "holds a completed core run of this case")) << r.err;
  EXPECT_EQ(text_of(out / "run.json"), before);

  // a bad case into a taken folder: both refusals said, the folder left as it was
  const fs::path bad = write_case(dir, "bad.json", R"({"case_type": "scene"})");
  r = run(dir, "run " + bad.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "$.domain: is required")) << r.err;
  EXPECT_TRUE(contains(r.err, "holds a completed core run")) << r.err;
  EXPECT_EQ(text_of(out / "run.json"), before);

  // a folder that holds something else
  fs::create_directories(dir / "notes");
  std::ofstream(dir / "notes" / "todo.txt") << "keep\n";
  r = run(dir, "run " + a.string() + " --out " + (dir / "notes").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "is not empty (1 entries: todo.txt) and holds no run")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "notes" / "run.json"));
}

TEST(RunFolder, MetricsMeasureOnlyTheStagesRunJsonLists) {
  const fs::path dir = scratch("metrics_stages");
  const fs::path c = write_case(dir, "case.json", kScene);
  const fs::path out = dir / "out";
  ASSERT_EQ(run(dir, "run " + c.string() + " --out " + out.string()).status, 0);
  const json listed = record_of(out)["stages"];
  EXPECT_EQ(listed, json({"t0000", "t0001", "final"}));
  // a snapshot the run did not write (another run's, left in the folder) is not measured
  fs::copy_file(out / "snapshots" / "t0001.csv", out / "snapshots" / "t0007.csv");
  ASSERT_EQ(run(dir, "metrics " + out.string()).status, 0);
  const json metrics = json::parse(std::ifstream(out / "metrics.json"));
  EXPECT_EQ(metrics["stages"], listed);
  for (const json& m : metrics["metrics"]) EXPECT_NE(m["stage"], "t0007");
}

// run.json's threads is what the engine used, threads_requested what --threads said (0: none):
// a one-particle scene runs on one thread by the engine's pick, on two when two are requested.
TEST(RunRecord, ThreadsIsWhatTheEngineUsedBesideWhatWasRequested) {
  const fs::path dir = scratch("threads");
  const fs::path c = write_case(dir, "case.json", kScene);
  Result r = run(dir, "run " + c.string() + " --out " + (dir / "default").string());
  ASSERT_EQ(r.status, 0) << r.err;
  json rec = record_of(dir / "default");
  EXPECT_EQ(rec["threads_requested"], 0);
  EXPECT_EQ(rec["threads"], 1);
  EXPECT_EQ(rec["segments"][0]["threads"], 1);
  r = run(dir, "run " + c.string() + " --out " + (dir / "two").string() + " --threads 2");
  ASSERT_EQ(r.status, 0) << r.err;
  rec = record_of(dir / "two");
  EXPECT_EQ(rec["threads_requested"], 2);
  EXPECT_EQ(rec["threads"], 2);
  EXPECT_EQ(rec["segments"][0]["threads"], 2);
}

TEST(RunFolder, CompletionLineNamesParaViewFilesOnlyWhenWritten) {
  const fs::path dir = scratch("completion");
  json no_vtk = json::parse(kScene);
  no_vtk["output"]["vtk"] = false;
  const fs::path c = write_case(dir, "case.json", no_vtk.dump());
  Result r = run(dir, "run " + c.string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "snapshots in")) << r.out;
  EXPECT_FALSE(contains(r.out, "vtk")) << r.out;
  EXPECT_FALSE(fs::exists(dir / "out" / "vtk"));
  const fs::path with = write_case(dir, "vtk.json", kScene);
  r = run(dir, "run " + with.string() + " --out " + (dir / "with").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.out, (dir / "with" / "vtk" / "run.pvd").string())) << r.out;
}

TEST(RunRecord, CaseFileThatIsNotUtf8EndsFailedWithItsError) {
  const fs::path dir = scratch("utf8");
  std::string text = kScene;
  text.replace(text.find("\"scene\""), 7, "\"sc\xff\xfe" "ene\"");
  const fs::path c = write_case(dir, "case.json", text);
  const Result r = run(dir, "run " + c.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 2);
  const json record = record_of(dir / "out");
  EXPECT_EQ(record["status"], "failed");
  const std::string error = record["error"];
  EXPECT_TRUE(contains(error, c.string() + ": is not valid UTF-8 at line 2, column 19")) << error;
  EXPECT_EQ(ff::io::printable(error), error) << "the message quotes no invalid byte";
}

// Each write of a run fails in turn: the run ends with status 2 and run.json says "failed"
// with the write's error; when it is run.json that cannot be written at the end, stderr says so
// and the last good run.json stays.
TEST(RunRecord, EveryFailedWriteEndsInAFinalStatus) {
  if (!fault_injection()) GTEST_SKIP() << "built without FINEFLOW_FAULT_INJECTION";
  const fs::path dir = scratch("faults");
  const fs::path scene = write_case(dir, "scene.json", kScene);
  const fs::path pile = write_case(dir, "pile.json", kPile);
  struct Fault {
    std::string spec, file;  // FINEFLOW_FAIL_WRITE and the file its error names
    const fs::path* c;
  };
  const Fault faults[] = {{"case.json", "case.json", &scene},     {"run.json:2", "run.json", &scene},
                          {"run.json:5", "run.json", &scene},     {"snapshot:1", "t0000.csv", &scene},
                          {"snapshot:3", "final.csv", &scene},    {"series:2", "series.csv", &scene},
                          {"vtk:3", "t0001.vtp", &scene},         {"pvd:2", "run.pvd", &scene},
                          {"checkpoint:2", "checkpoint.json", &pile}};
  int k = 0;
  for (const Fault& f : faults) {
    const fs::path out = dir / ("out" + std::to_string(k++));
    const Result r = run(dir, "run " + f.c->string() + " --out " + out.string() + kCheckpoints,
                         "FINEFLOW_FAIL_WRITE=" + f.spec);
    EXPECT_EQ(r.status, 2) << f.spec;
    const json record = record_of(out);
    EXPECT_EQ(record["status"], "failed") << f.spec;
    const std::string error = record["error"].is_string() ? record["error"].get<std::string>() : "";
    EXPECT_TRUE(contains(error, "cannot write") && contains(error, f.file)) << f.spec << ": " << error;
    EXPECT_TRUE(contains(r.err, error)) << r.err;
  }

  // run.json's own first write: nothing to record in; the run does not start
  Result r = run(dir, "run " + scene.string() + " --out " + (dir / "first").string(), "FINEFLOW_FAIL_WRITE=run.json:1");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "the run does not start")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "first" / "run.json"));

  // run.json fails from its 4th write on (the first stage's): the failure cannot be recorded;
  // stderr says so and run.json keeps its 3rd state (the run's plan, no stage yet), whole
  r = run(dir, "run " + scene.string() + " --out " + (dir / "last").string(), "FINEFLOW_FAIL_WRITE=run.json:4+");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "the run's final status (failed) is not recorded")) << r.err;
  const json kept = record_of(dir / "last");
  EXPECT_EQ(kept["status"], "running");
  EXPECT_TRUE(kept.contains("total_steps"));
  EXPECT_FALSE(kept.contains("stages"));
  EXPECT_FALSE(fs::exists(dir / "last" / "run.json.partial"));

  // the final write of a completed run: reported, the last good record stays
  r = run(dir, "run " + scene.string() + " --out " + (dir / "end").string(), "FINEFLOW_FAIL_WRITE=run.json:7");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "the run's final status (completed) is not recorded")) << r.err;
  EXPECT_EQ(record_of(dir / "end")["stages"], json({"t0000", "t0001", "final"}));

  // metrics.json
  ASSERT_EQ(run(dir, "run " + scene.string() + " --out " + (dir / "good").string()).status, 0);
  r = run(dir, "metrics " + (dir / "good").string(), "FINEFLOW_FAIL_WRITE=metrics.json");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "cannot write " + (dir / "good" / "metrics.json").string())) << r.err;
  EXPECT_FALSE(fs::exists(dir / "good" / "metrics.json"));
}

// A run that failed after its checkpoints, continued: the same result as a run that never
// stopped, and run.json's totals over both segments.
TEST(RunRecord, ResumedRunRecordsTotalsOverItsSegments) {
  if (!fault_injection()) GTEST_SKIP() << "built without FINEFLOW_FAULT_INJECTION";
  const fs::path dir = scratch("segments");
  const fs::path pile = write_case(dir, "pile.json", kPile);
  ASSERT_EQ(run(dir, "run " + pile.string() + " --out " + (dir / "whole").string() + kCheckpoints).status, 0);
  const json whole = record_of(dir / "whole");
  ASSERT_GE(whole["checkpoints_written"].get<int>(), 3) << "the case writes checkpoints";

  // the second stage's snapshot fails: the run stops after its checkpoints
  const fs::path out = dir / "out";
  Result r = run(dir, "run " + pile.string() + " --out " + out.string() + kCheckpoints, "FINEFLOW_FAIL_WRITE=snapshot:2");
  ASSERT_EQ(r.status, 2);
  ASSERT_TRUE(fs::exists(out / "checkpoint.json"));
  EXPECT_EQ(record_of(out)["status"], "failed");
  // another case may not take the folder; `--resume` is what to do
  json other = json::parse(kPile);
  other["seed"] = 6;
  const fs::path second = write_case(dir, "other.json", other.dump());
  r = run(dir, "run " + second.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "holds a failed core run of case " + whole["case_id"].get<std::string>() +
                                  " with a checkpoint")) << r.err;
  EXPECT_TRUE(contains(r.err, "`fineflow run --resume " + out.string() + "`")) << r.err;
  // the same case continues its own run
  r = run(dir, "run " + pile.string() + " --out " + out.string() + kCheckpoints);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "continuing it")) << r.err;

  const json record = record_of(out);
  EXPECT_EQ(record["status"], "completed");
  EXPECT_EQ(record["steps"], whole["steps"]);
  EXPECT_EQ(record["start"], record["segments"][0]["start"]) << "a resumed run keeps its start";
  EXPECT_EQ(text_of(out / "snapshots" / "deposited.csv"), text_of(dir / "whole" / "snapshots" / "deposited.csv"));
  const json& segments = record["segments"];
  ASSERT_EQ(segments.size(), 2u);
  // the first segment counts up to the checkpoint the second resumed from
  EXPECT_EQ(segments[0]["first_step"], 0);
  EXPECT_EQ(segments[1]["first_step"], record["resumed_from_step"]);
  EXPECT_EQ(segments[0]["steps"], record["resumed_from_step"]);
  EXPECT_EQ(segments[0]["steps"].get<std::int64_t>() + segments[1]["steps"].get<std::int64_t>(),
            record["steps"].get<std::int64_t>());
  double wall = 0, compute = 0, particle_steps = 0;
  int checkpoints = 0;
  for (const json& s : segments) {
    wall += s["wall_seconds"].get<double>();
    compute += s["compute_seconds"].get<double>();
    particle_steps += s["particle_steps"].get<double>();
    checkpoints += s["checkpoints_written"].get<int>();
    EXPECT_GT(s["compute_seconds"].get<double>(), 0.0);
    EXPECT_GE(s["wall_seconds"].get<double>(), s["compute_seconds"].get<double>());
  }
  EXPECT_GE(segments[0]["checkpoints_written"].get<int>(), 1);
  EXPECT_EQ(record["checkpoints_written"].get<int>(), checkpoints);
  EXPECT_DOUBLE_EQ(record["wall_seconds"].get<double>(), wall);
  EXPECT_DOUBLE_EQ(record["compute_seconds"].get<double>(), compute);
  EXPECT_DOUBLE_EQ(particle_steps, record["steps"].get<double>() * record["particles"].get<double>());
  EXPECT_DOUBLE_EQ(record["particle_steps_per_second"].get<double>(), particle_steps / compute);
}

}  // namespace
