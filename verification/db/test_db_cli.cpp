// `fineflow db` as users and parallel workers run it: separate processes, exit codes.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdlib>

#include "results_db/results_db.hpp"
#include "verification/db/run_fixtures.hpp"

extern char** environ;

namespace {

using namespace ff::test_db;

// Starts `fineflow ARGS...` with its output in `log`; returns the pid.
pid_t spawn_fineflow(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all = {FINEFLOW_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, FINEFLOW_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

int wait_exit(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

int fineflow(const std::vector<std::string>& args, const fs::path& log) { return wait_exit(spawn_fineflow(args, log)); }

std::int64_t rows(const fs::path& file, const std::string& table) {
  const ff::results_db::Database db(file.string(), ff::results_db::Database::Mode::read_only);
  return count(db.handle(), table);
}

// Several processes at once, each with its own runs, into one database that none of them
// created beforehand (so they also race to create and migrate it): nothing is lost.
TEST(DbCommand, ConcurrentIngestsLoseNothing) {
  const fs::path dir = scratch("concurrent");
  const fs::path db = dir / "results.db";
  constexpr int kWorkers = 6, kRunsEach = 3, kMetrics = 150;
  std::vector<std::vector<std::string>> commands;
  for (int w = 0; w < kWorkers; ++w) {
    std::vector<std::string> args = {"db", "ingest", "--db", db.string(), "--study", "parallel"};
    for (int k = 0; k < kRunsEach; ++k) {
      const int index = w * kRunsEach + k;
      args.push_back(write_run(dir / ("run" + std::to_string(index)), {.index = index, .metrics = kMetrics}).string());
    }
    commands.push_back(args);
  }
  // Twice: the second wave, into the existing database, must find every run already there.
  for (const char* wave : {"first", "second"}) {
    SCOPED_TRACE(std::string(wave) + " wave");
    std::vector<pid_t> pids;
    for (int w = 0; w < kWorkers; ++w) {
      pids.push_back(spawn_fineflow(commands[w], dir / ("worker" + std::to_string(w) + ".log")));
      ASSERT_GT(pids.back(), 0);
    }
    for (int w = 0; w < kWorkers; ++w)
      EXPECT_EQ(wait_exit(pids[w]), 0) << bytes(dir / ("worker" + std::to_string(w) + ".log"));
  }
  for (int w = 0; w < kWorkers; ++w) {
    const std::string log = bytes(dir / ("worker" + std::to_string(w) + ".log"));
    EXPECT_EQ(log.find("added"), std::string::npos) << log;
    EXPECT_NE(log.find("unchanged"), std::string::npos) << log;
  }
  const int runs = kWorkers * kRunsEach;
  EXPECT_EQ(rows(db, "runs"), runs);
  EXPECT_EQ(rows(db, "cases"), runs);
  EXPECT_EQ(rows(db, "study_cases"), runs);
  EXPECT_EQ(rows(db, "studies"), 1);
  EXPECT_EQ(rows(db, "code_versions"), 1);
  EXPECT_EQ(rows(db, "metrics"), runs * (kMetrics + 1));
  EXPECT_EQ(rows(db, "series_points"), runs * 5);
}

TEST(DbCommand, ABadFolderFailsAloneAndTheExitSaysSo) {
  const fs::path dir = scratch("mixed");
  const fs::path db = dir / "results.db";
  const fs::path good1 = write_run(dir / "good1", {.index = 1});
  const fs::path bad = write_run(dir / "bad", {.index = 2});
  std::ofstream(bad / "metrics.json") << "{\"format\": \"fineflow-metrics\", \"version\": 1, \"metrics\": [";
  const fs::path good2 = write_run(dir / "good2", {.index = 3}, false);
  EXPECT_EQ(fineflow({"db", "ingest", good1.string(), bad.string(), good2.string(), "--db", db.string()}, dir / "log"), 1);
  const std::string log = bytes(dir / "log");
  EXPECT_NE(log.find((bad / "metrics.json").string() + ": is not valid JSON"), std::string::npos) << log;
  EXPECT_NE(log.find("1 of 3 run folders failed"), std::string::npos) << log;
  EXPECT_EQ(rows(db, "runs"), 2);
  EXPECT_EQ(rows(db, "metrics"), 5);  // good1's; good2 has no metrics.json
  // Run again: the good ones are unchanged, the bad one still fails.
  EXPECT_EQ(fineflow({"db", "ingest", good1.string(), bad.string(), good2.string(), "--db", db.string()}, dir / "log"), 1);
  EXPECT_EQ(bytes(dir / "log").find("added"), std::string::npos);
  EXPECT_EQ(rows(db, "runs"), 2);
  EXPECT_EQ(fineflow({"db", "info", "--db", db.string()}, dir / "info"), 0);
  EXPECT_NE(bytes(dir / "info").find("schema version " + std::to_string(ff::results_db::latest_version())), std::string::npos);
  EXPECT_FALSE(fs::exists(db.string() + "-wal"));  // readers and writers leave no -wal behind
}

TEST(DbCommand, ARefusedDatabaseStopsTheCommandUntouched) {
  const fs::path dir = scratch("refused");
  const fs::path db = dir / "results.db";
  const fs::path run = write_run(dir / "run", {.index = 1});
  ASSERT_EQ(fineflow({"db", "ingest", run.string(), "--db", db.string()}, dir / "log"), 0);
  {
    sqlite3* raw = nullptr;
    sqlite3_open(db.c_str(), &raw);
    ff::results_db::exec(raw, "PRAGMA user_version = 99");
    sqlite3_close(raw);
  }
  const std::string original = bytes(db);
  const fs::path other = write_run(dir / "other", {.index = 2});
  for (const std::string command : {"ingest", "info", "migrate"}) {
    std::vector<std::string> args = {"db", command, "--db", db.string()};
    if (command == "ingest") args.push_back(other.string());
    EXPECT_EQ(fineflow(args, dir / "log"), 2) << command;
    const std::string log = bytes(dir / "log");
    EXPECT_NE(log.find("schema version 99 is newer than this fineflow knows"), std::string::npos) << log;
    EXPECT_EQ(bytes(db), original) << command;
  }
}

TEST(DbCommand, InfoReportsAnOlderDatabaseAndMigrateUpgradesIt) {
  const fs::path dir = scratch("migrate");
  const fs::path db = dir / "old.db";
  std::ofstream(db).close();  // version 0: an empty file
  EXPECT_EQ(fineflow({"db", "info", "--db", db.string()}, dir / "log"), 0);
  EXPECT_NE(bytes(dir / "log").find("schema version 0"), std::string::npos) << bytes(dir / "log");
  EXPECT_EQ(fs::file_size(db), 0u);
  EXPECT_EQ(fineflow({"db", "migrate", "--db", db.string()}, dir / "log"), 0);
  const ff::results_db::Database read(db.string(), ff::results_db::Database::Mode::read_only);
  EXPECT_EQ(read.schema_version(), ff::results_db::latest_version());
}

// What `fineflow run` writes today is ingested as it is (no metrics.json yet: no metric rows);
// a run whose case file did not parse has no case id and is refused, naming the field.
TEST(DbCommand, IngestsTheRunFolderOfFineflowRun) {
  const fs::path dir = scratch("real_run");
  const json scene = {
      {"case_type", "scene"},
      {"domain", {{"lo", {0, 0, 0}}, {"hi", {"400 um", "400 um", "400 um"}}, {"periodic", {false, true, false}}}},
      {"duration", "0.02 ms"},
      {"output", {{"vtk", false}}},
      {"particles", {{{"radius", "20 um"}, {"position", {"100 um", "100 um", "25 um"}}}}},
      {"walls", {{{"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 0, 1}}}}}};
  write(dir / "case.json", scene);
  ASSERT_EQ(fineflow({"run", (dir / "case.json").string(), "--out", (dir / "good").string()}, dir / "log"), 0)
      << bytes(dir / "log");
  json bad = scene;
  bad["duration"] = "-1 ms";
  write(dir / "bad_case.json", bad);
  ASSERT_NE(fineflow({"run", (dir / "bad_case.json").string(), "--out", (dir / "bad").string()}, dir / "log"), 0);

  const fs::path db = dir / "results.db";
  EXPECT_EQ(fineflow({"db", "ingest", (dir / "good").string(), (dir / "bad").string(), "--db", db.string()}, dir / "log"), 1);
  const std::string log = bytes(dir / "log");
  EXPECT_NE(log.find("run.json: $.case_id: is required"), std::string::npos) << log;
  const json record = json::parse(std::ifstream(dir / "good" / "run.json"));
  const ff::results_db::Database read(db.string(), ff::results_db::Database::Mode::read_only);
  ff::results_db::Statement s(read.handle(),
                              "SELECT r.case_id, r.status, r.steps, v.code_version, v.dirty, c.case_type "
                              "FROM runs r JOIN code_versions v ON v.id = r.code_version_id JOIN cases c USING (case_id)");
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.text(0), record["case_id"].get<std::string>());
  EXPECT_EQ(s.text(1), "completed");
  EXPECT_EQ(s.integer(2), record["steps"].get<std::int64_t>());
  EXPECT_EQ(s.text(3), record["code_version"].get<std::string>());
  EXPECT_EQ(s.integer(4), record["dirty"].get<bool>() ? 1 : 0);
  EXPECT_EQ(s.text(5), "scene");
  EXPECT_FALSE(s.step());
  EXPECT_EQ(count(read.handle(), "metrics"), 0);
}

}  // namespace
