// results_db in process: round trip, idempotence, replacement of recomputed metrics, rollback of
// a run that fails half-way, clear errors for bad run folders, migrations and refusals.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <functional>
#include <map>

#include "results_db/results_db.hpp"
#include "verification/db/run_fixtures.hpp"

namespace {

using namespace ff::test_db;
using ff::results_db::Database;
using ff::results_db::IngestResult;
using ff::results_db::Statement;

// The error message of an ingest that must fail.
std::string ingest_error(Database& db, const fs::path& run, const std::string& study = {}) {
  try {
    db.ingest(run.string(), study);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(ResultsDb, RoundTripKeepsEveryField) {
  const fs::path dir = scratch("roundtrip");
  const RunSpec spec{.index = 3, .metrics = 6};
  const fs::path run = write_run(dir / "run3", spec);
  Database db((dir / "r.db").string());
  const IngestResult r = db.ingest(run.string(), "paper");
  EXPECT_EQ(r.outcome, IngestResult::Outcome::added);
  EXPECT_EQ(r.metrics, 7u);
  EXPECT_EQ(r.series, 1u);
  EXPECT_TRUE(r.joined_study);

  Statement v(db.handle(), "SELECT code_version, commit_sha, dirty, build_type, compiler FROM code_versions");
  ASSERT_TRUE(v.step());
  EXPECT_EQ(v.text(0), spec.code_version);
  EXPECT_EQ(v.text(1), "0123456789abcdef0123456789abcdef01234567");
  EXPECT_EQ(v.integer(2), 0);
  EXPECT_EQ(v.text(3), "Release");
  EXPECT_EQ(v.text(4), "GNU 12.2.0");

  Statement c(db.handle(), "SELECT case_id, case_type, name, seed, scale, fine_fraction, z0, canonical FROM cases");
  ASSERT_TRUE(c.step());
  EXPECT_EQ(c.text(0), case_id(3));
  EXPECT_EQ(c.text(1), "spreading");
  EXPECT_EQ(c.text(2), "spread 3");
  EXPECT_EQ(c.integer(3), 3);
  EXPECT_EQ(c.text(4), "smoke");
  EXPECT_EQ(c.real(5), 0.01 * 3);  // exact: SQLite REAL is the same double
  EXPECT_EQ(c.real(6), 7e-10);
  EXPECT_EQ(json::parse(c.text(7)), case_json(3));

  Statement p(db.handle(), "SELECT name, value, text FROM case_parameters ORDER BY name");
  std::vector<std::string> names;
  while (p.step()) {
    names.push_back(p.text(0));
    if (p.text(0) == "blade.gap") { EXPECT_EQ(p.real(1), 1.5e-4); }
    if (p.text(0) == "flags") { EXPECT_EQ(p.text(2), "[true,false,true]"); }
    if (p.text(0) == "materials.steel.z0") { EXPECT_EQ(p.real(1), 7e-10); }
  }
  EXPECT_EQ(names, (std::vector<std::string>{"blade.gap", "blade.speed", "case_type", "fine_fraction", "flags",
                                             "materials.steel.density", "materials.steel.z0", "name", "scale", "seed"}));

  Statement run_row(db.handle(),
                    "SELECT solver, solver_version, host, threads, started, ended, wall_seconds, steps, "
                    "simulated_time, particles, dt, particle_steps_per_second, status, error, stages, "
                    "metrics_code_version, run_dir FROM runs");
  ASSERT_TRUE(run_row.step());
  EXPECT_EQ(run_row.text(0), "core");
  EXPECT_EQ(run_row.text(1), spec.code_version);
  EXPECT_EQ(run_row.text(2), "testhost");
  EXPECT_EQ(run_row.integer(3), 2);
  EXPECT_EQ(run_row.text(4), "2026-12-13T07:00:00Z");
  EXPECT_EQ(run_row.text(5), "2026-12-13T07:05:00Z");
  EXPECT_EQ(run_row.real(6), 300.25);
  EXPECT_EQ(run_row.integer(7), 123456);
  EXPECT_EQ(run_row.real(8), 0.0125);
  EXPECT_EQ(run_row.integer(9), 8000);
  EXPECT_EQ(run_row.real(10), 1.0e-7);
  EXPECT_EQ(run_row.real(11), 4.125e6);
  EXPECT_EQ(run_row.text(12), "completed");
  EXPECT_TRUE(run_row.is_null(13));
  EXPECT_EQ(run_row.text(14), R"(["deposited","blade_1","final"])");
  EXPECT_EQ(run_row.text(15), spec.code_version);
  EXPECT_EQ(run_row.text(16), fs::absolute(run).lexically_normal().string());

  Statement m(db.handle(), "SELECT name, stage, value, unit, note FROM metrics ORDER BY name");
  int seen = 0;
  while (m.step()) {
    ++seen;
    if (m.text(0) == "projection_index") {
      EXPECT_TRUE(m.is_null(2));
      EXPECT_EQ(m.text(4), "fewer than 3 fines");
      continue;
    }
    const int k = std::stoi(m.text(0).substr(7));
    EXPECT_EQ(m.real(2), metric_value(3, k)) << m.text(0);  // bit for bit
    EXPECT_EQ(m.text(1), k % 2 ? "final" : "deposited");
    EXPECT_EQ(m.text(3), "1");
    EXPECT_TRUE(m.is_null(4));
  }
  EXPECT_EQ(seen, 7);

  Statement s(db.handle(),
              "SELECT s.name, s.stage, s.x_unit, s.unit, p.idx, p.x, p.value FROM series s "
              "JOIN series_points p ON p.series_id = s.id ORDER BY p.idx");
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(s.step());
    EXPECT_EQ(s.text(0), "req_histogram");
    EXPECT_EQ(s.text(2), "m");
    EXPECT_EQ(s.integer(4), k);
    EXPECT_EQ(s.real(5), 1e-6 * (k + 1) / 3.0);
    if (k == 2) {
      EXPECT_TRUE(s.is_null(6));
    } else {
      EXPECT_EQ(s.real(6), 30 + k);
    }
  }
  EXPECT_FALSE(s.step());

  Statement member(db.handle(), "SELECT s.name, m.case_id FROM study_cases m JOIN studies s ON s.id = m.study_id");
  ASSERT_TRUE(member.step());
  EXPECT_EQ(member.text(0), "paper");
  EXPECT_EQ(member.text(1), case_id(3));
  // The convenience view joins the same rows.
  EXPECT_EQ(count(db.handle(), "run_metrics"), 7);
}

TEST(ResultsDb, IngestingTheSameRunTwiceAddsNothing) {
  const fs::path dir = scratch("idempotent");
  const fs::path a = write_run(dir / "a", {.index = 1});
  const fs::path b = write_run(dir / "b", {.index = 2});
  Database db((dir / "r.db").string());
  db.ingest(a.string(), "paper");
  db.ingest(b.string(), "paper");
  const std::string before = dump(db.handle());
  EXPECT_EQ(db.ingest(a.string(), "paper").outcome, IngestResult::Outcome::unchanged);
  EXPECT_EQ(db.ingest(b.string(), "paper").outcome, IngestResult::Outcome::unchanged);
  EXPECT_EQ(dump(db.handle()), before);
  EXPECT_EQ(count(db.handle(), "runs"), 2);
  EXPECT_EQ(count(db.handle(), "metrics"), 10);
  // A second study adds only the membership.
  const IngestResult r = db.ingest(a.string(), "other");
  EXPECT_EQ(r.outcome, IngestResult::Outcome::unchanged);
  EXPECT_TRUE(r.joined_study);
  EXPECT_EQ(count(db.handle(), "study_cases"), 3);
  EXPECT_EQ(count(db.handle(), "runs"), 2);
}

TEST(ResultsDb, ARunAgainWithAnotherStartOrCodeVersionIsANewRun) {
  const fs::path dir = scratch("newrun");
  Database db((dir / "r.db").string());
  db.ingest(write_run(dir / "a", {.index = 1}).string());
  db.ingest(write_run(dir / "b", {.index = 1, .start = "2026-12-13T08:00:00Z"}).string());
  db.ingest(write_run(dir / "c", {.index = 1, .code_version = "v0.2"}).string());
  EXPECT_EQ(count(db.handle(), "runs"), 3);
  EXPECT_EQ(count(db.handle(), "cases"), 1);
  EXPECT_EQ(count(db.handle(), "code_versions"), 2);
  EXPECT_EQ(count(db.handle(), "metrics"), 15);
}

TEST(ResultsDb, ReingestBringsTheRunToItsFolder) {
  const fs::path dir = scratch("reingest");
  Database db((dir / "r.db").string());
  // Ingested while running, without metrics: then completed, then its metrics recomputed.
  const fs::path run = write_run(dir / "a", {.index = 4, .status = "running"}, false);
  const IngestResult first = db.ingest(run.string());
  EXPECT_FALSE(first.has_metrics);
  EXPECT_EQ(count(db.handle(), "metrics"), 0);

  write_run(run, {.index = 4, .metrics = 6});
  const IngestResult second = db.ingest(run.string());
  EXPECT_EQ(second.outcome, IngestResult::Outcome::updated);
  EXPECT_EQ(second.run_id, first.run_id);
  EXPECT_EQ(count(db.handle(), "runs"), 1);
  EXPECT_EQ(count(db.handle(), "metrics"), 7);
  Statement status(db.handle(), "SELECT status, steps FROM runs");
  ASSERT_TRUE(status.step());
  EXPECT_EQ(status.text(0), "completed");
  EXPECT_EQ(status.integer(1), 123456);

  json recomputed = metrics_json({.index = 4, .metrics = 2});
  recomputed["code_version"] = "v0.3";
  recomputed["metrics"][0]["value"] = 42.5;
  write(run / "metrics.json", recomputed);
  const IngestResult third = db.ingest(run.string());
  EXPECT_EQ(third.outcome, IngestResult::Outcome::updated);
  EXPECT_TRUE(third.metrics_replaced);
  EXPECT_EQ(count(db.handle(), "metrics"), 3);
  EXPECT_EQ(count(db.handle(), "series_points"), 5);
  Statement m(db.handle(), "SELECT value FROM metrics WHERE name = 'metric_0'");
  ASSERT_TRUE(m.step());
  EXPECT_EQ(m.real(0), 42.5);
  Statement v(db.handle(), "SELECT metrics_code_version FROM runs");
  ASSERT_TRUE(v.step());
  EXPECT_EQ(v.text(0), "v0.3");

  fs::remove(run / "metrics.json");  // the folder is the truth: no metrics.json, no metrics
  EXPECT_TRUE(db.ingest(run.string()).metrics_replaced);
  EXPECT_EQ(count(db.handle(), "metrics"), 0);
  EXPECT_EQ(count(db.handle(), "series"), 0);
  EXPECT_EQ(count(db.handle(), "series_points"), 0);
}

TEST(ResultsDb, AFailedRunIsIngestedWithItsError) {
  const fs::path dir = scratch("failed");
  Database db((dir / "r.db").string());
  const IngestResult r = db.ingest(write_run(dir / "a", {.index = 5, .status = "failed"}, false).string());
  EXPECT_EQ(r.status, "failed");
  Statement s(db.handle(), "SELECT status, error, steps, metrics_digest FROM runs");
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.text(0), "failed");
  EXPECT_EQ(s.text(1), "stability check: particle 17 moved more than its radius in one step");
  EXPECT_TRUE(s.is_null(2));
  EXPECT_TRUE(s.is_null(3));
  EXPECT_EQ(count(db.handle(), "metrics"), 0);
}

// Metrics malformed part-way through: the entries before the bad one were already inserted
// when it is met, and the transaction takes them back.
TEST(ResultsDb, AnIngestFailingHalfWayLeavesNothing) {
  const fs::path dir = scratch("rollback");
  Database db((dir / "r.db").string());
  db.ingest(write_run(dir / "good", {.index = 1}).string());
  const std::string before = dump(db.handle());

  struct Breakage {
    std::string path_in_message;
    std::function<void(json&)> apply;
  };
  const std::vector<Breakage> breakages = {
      {"metrics.json: $.metrics[6].value: must be a number, is a string",
       [](json& m) { m["metrics"][6]["value"] = "0.5"; }},
      {"metrics.json: $.metrics[7]: repeats (name, stage) = (metric_1, final)",
       [](json& m) { m["metrics"][7] = m["metrics"][1]; }},
      {"metrics.json: $.metrics[8].unit: is required", [](json& m) { m["metrics"][8].erase("unit"); }},
      {"metrics.json: $.metrics[5].name: is \"Bad-Name\", names are snake_case",
       [](json& m) { m["metrics"][5]["name"] = "Bad-Name"; }},
      {"metrics.json: $.series[0]: x has 5 entries but value has 4",
       [](json& m) { m["series"][0]["value"].erase(4); }},
      {"metrics.json: $.series[0].x[3]: must be a number, is a string",
       [](json& m) { m["series"][0]["x"][3] = "3 um"; }},
  };
  for (std::size_t i = 0; i < breakages.size(); ++i) {
    const RunSpec spec{.index = 10 + static_cast<int>(i), .metrics = 10};
    const fs::path run = write_run(dir / ("bad" + std::to_string(i)), spec);
    json m = metrics_json(spec);
    breakages[i].apply(m);
    write(run / "metrics.json", m);
    const std::string error = ingest_error(db, run, "paper");
    EXPECT_TRUE(contains(error, breakages[i].path_in_message)) << error;
    EXPECT_EQ(dump(db.handle()), before) << "after " << error;  // no run, case, version or study row
  }

  // A run already in the database whose metrics.json is recomputed badly keeps its old rows.
  const fs::path good = dir / "good";
  json m = metrics_json({.index = 1, .metrics = 10});
  m["metrics"][9]["value"] = json::object();
  write(good / "metrics.json", m);
  EXPECT_TRUE(contains(ingest_error(db, good), "$.metrics[9].value")) << ingest_error(db, good);
  EXPECT_EQ(dump(db.handle()), before);
}

TEST(ResultsDb, BadRunFoldersNameTheFileAndField) {
  const fs::path dir = scratch("badfolders");
  Database db((dir / "r.db").string());
  const std::string before = dump(db.handle());
  auto broken = [&](const std::string& name, const std::function<void(const fs::path&)>& breakage) {
    const fs::path run = write_run(dir / name, {.index = 20});
    breakage(run);
    return ingest_error(db, run);
  };
  auto edit = [](const fs::path& file, const std::function<void(json&)>& change) {
    json j = json::parse(std::ifstream(file));
    change(j);
    write(file, j);
  };
  std::string e;
  e = broken("norun", [](const fs::path& r) { fs::remove(r / "run.json"); });
  EXPECT_TRUE(contains(e, "run.json: cannot open the file")) << e;
  e = broken("nocase", [](const fs::path& r) { fs::remove(r / "case.json"); });
  EXPECT_TRUE(contains(e, "case.json: cannot open the file")) << e;
  e = broken("truncated", [](const fs::path& r) {
    const std::string text = bytes(r / "run.json");
    std::ofstream(r / "run.json") << text.substr(0, text.size() / 2);
  });
  EXPECT_TRUE(contains(e, "run.json: is not valid JSON")) << e;
  e = broken("truncatedmetrics", [](const fs::path& r) {
    const std::string text = bytes(r / "metrics.json");
    std::ofstream(r / "metrics.json") << text.substr(0, text.size() / 2);
  });
  EXPECT_TRUE(contains(e, "metrics.json: is not valid JSON")) << e;
  e = broken("nocaseid", [&](const fs::path& r) { edit(r / "run.json", [](json& j) { j.erase("case_id"); }); });
  EXPECT_TRUE(contains(e, "run.json: $.case_id: is required")) << e;
  e = broken("status", [&](const fs::path& r) { edit(r / "run.json", [](json& j) { j["status"] = "done"; }); });
  EXPECT_TRUE(contains(e, "run.json: $.status: is \"done\", allowed: \"completed\", \"failed\", \"running\"")) << e;
  e = broken("threads", [&](const fs::path& r) { edit(r / "run.json", [](json& j) { j["threads"] = "2"; }); });
  EXPECT_TRUE(contains(e, "run.json: $.threads: must be an integer, is a string")) << e;
  e = broken("start", [&](const fs::path& r) { edit(r / "run.json", [](json& j) { j["start"] = "13/12/2026"; }); });
  EXPECT_TRUE(contains(e, "run.json: $.start: is \"13/12/2026\", must be a UTC ISO 8601 time")) << e;
  e = broken("dirty", [&](const fs::path& r) { edit(r / "run.json", [](json& j) { j.erase("dirty"); }); });
  EXPECT_TRUE(contains(e, "run.json: $.dirty: is required")) << e;
  e = broken("format", [&](const fs::path& r) { edit(r / "metrics.json", [](json& j) { j["version"] = 2; }); });
  EXPECT_TRUE(contains(e, "metrics.json: $.version: is 2, this fineflow reads version 1")) << e;
  e = broken("caseid", [&](const fs::path& r) { edit(r / "metrics.json", [](json& j) { j["case_id"] = "x"; }); });
  EXPECT_TRUE(contains(e, "metrics.json: $.case_id: is \"x\" but run.json says")) << e;
  e = broken("nometrics", [&](const fs::path& r) { edit(r / "metrics.json", [](json& j) { j.erase("metrics"); }); });
  EXPECT_TRUE(contains(e, "metrics.json: $.metrics: is required")) << e;
  e = broken("casetype", [&](const fs::path& r) { edit(r / "case.json", [](json& j) { j["case_type"] = "repose"; }); });
  EXPECT_TRUE(contains(e, "case.json: $.case_type: is \"repose\" but run.json says \"spreading\"")) << e;
  EXPECT_TRUE(contains(ingest_error(db, dir / "missing"), "is not a run folder")) << ingest_error(db, dir / "missing");
  EXPECT_EQ(dump(db.handle()), before);

  // One case id must have one case: a different case.json under a known id is refused.
  db.ingest(write_run(dir / "first", {.index = 21}).string());
  const std::string with_first = dump(db.handle());
  e = broken("other", [&](const fs::path& r) {
    write(r / "run.json", run_json({.index = 21, .start = "2026-12-13T09:00:00Z"}));
    write(r / "metrics.json", metrics_json({.index = 21}));
    edit(r / "case.json", [](json& j) { j["seed"] = 99; });
  });
  EXPECT_TRUE(contains(e, "case.json: differs from the case " + case_id(21))) << e;
  EXPECT_EQ(dump(db.handle()), with_first);
}

// ---- schema versions ----

std::string fixture(int version) {
  const fs::path file = fs::path(FINEFLOW_SOURCE_DIR) / "verification/db/fixtures" / ("v" + std::to_string(version) + ".sql");
  return fs::exists(file) ? bytes(file) : std::string();
}

// The structure of a schema: every table's columns (name, type, not null, default, key),
// foreign keys and indexes, and the views' columns. Independent of how the CREATE text reads,
// so a table altered by a migration compares equal to the same table created whole.
std::string signature(sqlite3* db) {
  std::string out = "user_version " + std::to_string(ff::results_db::user_version(db)) + "\napplication_id " +
                    std::to_string(ff::results_db::query_integer(db, "PRAGMA application_id")) + "\n";
  Statement objects(db, "SELECT type, name FROM sqlite_master WHERE name NOT LIKE 'sqlite_%' ORDER BY type, name");
  while (objects.step()) {
    const std::string type = objects.text(0), name = objects.text(1);
    out += type + " " + name + "\n";
    auto table = [&](const std::string& sql) {
      sqlite3_stmt* s = nullptr;
      sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr);
      while (sqlite3_step(s) == SQLITE_ROW) {
        out += "  ";
        for (int c = 0; c < sqlite3_column_count(s); ++c) {
          const auto* t = sqlite3_column_text(s, c);
          out += std::string(t ? reinterpret_cast<const char*>(t) : "NULL") + "|";
        }
        out += "\n";
      }
      sqlite3_finalize(s);
    };
    if (type == "table" || type == "view") table("SELECT name, type, \"notnull\", dflt_value, pk, hidden FROM pragma_table_xinfo('" + name + "')");
    if (type == "table") {
      table("SELECT \"table\", \"from\", \"to\", on_update, on_delete FROM pragma_foreign_key_list('" + name + "') ORDER BY id, seq");
      table("SELECT l.name, l.\"unique\", l.origin, l.partial, i.name, i.\"desc\", i.key FROM pragma_index_list('" + name +
            "') l, pragma_index_xinfo(l.name) i ORDER BY l.name, i.seqno");
      table("SELECT wr FROM (SELECT CASE WHEN sql LIKE '%WITHOUT ROWID%' THEN 'without rowid' ELSE 'rowid' END AS wr "
            "FROM sqlite_master WHERE name = '" + name + "')");
    }
  }
  return out;
}

std::string reference_signature() {
  sqlite3* db = nullptr;
  sqlite3_open(":memory:", &db);
  ff::results_db::exec(db, ff::results_db::reference_schema());
  const std::string s = signature(db);
  sqlite3_close(db);
  return s;
}

std::map<std::string, std::int64_t> table_counts(sqlite3* db) {
  std::map<std::string, std::int64_t> out;
  std::vector<std::string> tables;
  Statement s(db, "SELECT name FROM sqlite_master WHERE type = 'table'");
  while (s.step()) tables.push_back(s.text(0));
  for (const auto& t : tables) out[t] = count(db, t);
  return out;
}

TEST(ResultsDbSchema, MigrationsAreNumberedFromOneWithoutGaps) {
  int expected = 1;
  for (const auto& m : ff::results_db::migrations()) EXPECT_EQ(m.version, expected++) << m.name;
  EXPECT_EQ(ff::results_db::latest_version(), expected - 1);
}

TEST(ResultsDbSchema, AFreshDatabaseHasTheReferenceSchema) {
  const fs::path dir = scratch("fresh");
  const Database db((dir / "r.db").string());
  EXPECT_EQ(db.schema_version(), ff::results_db::latest_version());
  EXPECT_EQ(signature(db.handle()), reference_signature());
  Statement mode(db.handle(), "PRAGMA journal_mode");
  ASSERT_TRUE(mode.step());
  EXPECT_EQ(mode.text(0), "wal");
}

// Every version's fixture loads into a database at that version: so the migration test below
// has sample rows for every older version once the next migration is added.
TEST(ResultsDbSchema, EveryVersionHasAFixtureThatLoads) {
  for (int v = 1; v <= ff::results_db::latest_version(); ++v) {
    const std::string sql = fixture(v);
    ASSERT_FALSE(sql.empty()) << "add verification/db/fixtures/v" << v << ".sql (sample rows at schema version " << v << ")";
    sqlite3* db = nullptr;
    sqlite3_open(":memory:", &db);
    ff::results_db::exec(db, "PRAGMA foreign_keys = ON");
    ff::results_db::migrate(db, v);
    EXPECT_NO_THROW(ff::results_db::exec(db, sql)) << "fixture v" << v;
    EXPECT_EQ(ff::results_db::query_integer(db, "SELECT count(*) FROM pragma_foreign_key_check"), 0);
    sqlite3_close(db);
  }
}

TEST(ResultsDbSchema, EveryOlderVersionMigratesToTheLatestKeepingItsRows) {
  const std::string reference = reference_signature();
  for (int v = 0; v < ff::results_db::latest_version(); ++v) {
    SCOPED_TRACE("from version " + std::to_string(v));
    const fs::path dir = scratch("migrate_v" + std::to_string(v));
    const fs::path file = dir / "old.db";
    std::map<std::string, std::int64_t> before;
    {
      sqlite3* old = nullptr;
      ASSERT_EQ(sqlite3_open(file.c_str(), &old), SQLITE_OK);
      if (v > 0) {
        ff::results_db::migrate(old, v);
        ff::results_db::exec(old, fixture(v));
      }
      before = table_counts(old);
      sqlite3_close(old);
    }
    Database db(file.string());
    EXPECT_EQ(db.schema_version(), ff::results_db::latest_version());
    EXPECT_EQ(signature(db.handle()), reference);
    EXPECT_EQ(ff::results_db::query_integer(db.handle(), "SELECT count(*) FROM pragma_foreign_key_check"), 0);
    Statement check(db.handle(), "PRAGMA integrity_check");
    ASSERT_TRUE(check.step());
    EXPECT_EQ(check.text(0), "ok");
    const auto after = table_counts(db.handle());
    for (const auto& [table, rows] : before)
      if (after.count(table)) { EXPECT_EQ(after.at(table), rows) << table; }
    // ...and takes new runs.
    db.ingest(write_run(dir / "run", {.index = 1}).string());
    EXPECT_EQ(count(db.handle(), "runs"), (before.count("runs") ? before.at("runs") : 0) + 1);
  }
}

// ---- refusals: the file is left byte for byte as it was ----

void expect_refused(const fs::path& file, const std::string& reason) {
  const std::string original = bytes(file);
  for (const auto mode : {Database::Mode::write, Database::Mode::read_only}) {
    try {
      Database db(file.string(), mode);
      ADD_FAILURE() << file << " was opened";
    } catch (const ff::results_db::RefusedError& e) {
      EXPECT_TRUE(contains(e.what(), reason)) << e.what();
      EXPECT_TRUE(contains(e.what(), file.string())) << e.what();
    }
    EXPECT_EQ(bytes(file), original);
  }
  // Reading a WAL-mode file may leave an empty -wal beside it (a read-only connection does not
  // remove it); no change was ever logged there.
  const fs::path wal = file.string() + "-wal";
  if (fs::exists(wal)) {
    EXPECT_EQ(fs::file_size(wal), 0u);
  }
}

TEST(ResultsDbSchema, ANewerSchemaIsRefusedUntouched) {
  const fs::path dir = scratch("newer");
  const fs::path file = dir / "newer.db";
  sqlite3* db = nullptr;
  sqlite3_open(file.c_str(), &db);
  ff::results_db::exec(db, ff::results_db::reference_schema());
  ff::results_db::exec(db, fixture(ff::results_db::latest_version()));
  ff::results_db::exec(db, "PRAGMA user_version = " + std::to_string(ff::results_db::latest_version() + 1));
  sqlite3_close(db);
  expect_refused(file, "schema version " + std::to_string(ff::results_db::latest_version() + 1) +
                           " is newer than this fineflow knows");
}

TEST(ResultsDbSchema, ACorruptFileIsRefusedUntouched) {
  const fs::path dir = scratch("corrupt");
  const fs::path text = dir / "text.db";
  std::ofstream(text) << "these are not the bytes of a database\n";
  expect_refused(text, "not a readable SQLite database or corrupt");

  // A real database with one page overwritten: the header reads fine, the page does not.
  const fs::path damaged = dir / "damaged.db";
  {
    Database db(damaged.string());
    for (int i = 0; i < 12; ++i) db.ingest(write_run(dir / ("run" + std::to_string(i)), {.index = i, .metrics = 40}).string());
  }
  std::string content = bytes(damaged);
  const std::size_t page = 4096, pages = content.size() / page;
  ASSERT_GE(pages, 6u);
  for (std::size_t k = 0; k < page; ++k) content[(pages / 2) * page + k] = static_cast<char>(0xA5 ^ (k * 37));
  std::ofstream(damaged, std::ios::binary | std::ios::trunc) << content;
  expect_refused(damaged, "not a readable SQLite database or corrupt");

  // Another program's SQLite database is not migrated into.
  const fs::path foreign = dir / "foreign.db";
  sqlite3* db = nullptr;
  sqlite3_open(foreign.c_str(), &db);
  ff::results_db::exec(db, "CREATE TABLE accounts (id INTEGER PRIMARY KEY, owner TEXT)");
  sqlite3_close(db);
  expect_refused(foreign, "not a fineflow results database");
}

TEST(ResultsDbSchema, ReadOnlyNeverMigrates) {
  const fs::path dir = scratch("readonly");
  const fs::path file = dir / "empty.db";
  std::ofstream(file).close();
  const Database db(file.string(), Database::Mode::read_only);
  EXPECT_EQ(db.schema_version(), 0);
  EXPECT_EQ(fs::file_size(file), 0u);
}

}  // namespace
