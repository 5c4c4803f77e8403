#pragma once
// Run folders written by hand for the results_db tests (never committed outputs), and helpers
// to look at a database file.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/io/json_reader.hpp"
#include "results_db/sqlite.hpp"

namespace ff::test_db {

namespace fs = std::filesystem;
using io::json;

// A fresh directory per test process (build trees may run these tests at the same time),
// removed at exit unless a test failed, so a failure leaves its files to look at.
inline fs::path scratch(const std::string& name) {
  struct Cleanup {
    std::vector<fs::path> dirs;
    ~Cleanup() {
      if (::testing::UnitTest::GetInstance()->Failed()) return;
      std::error_code ec;
      for (const auto& d : dirs) fs::remove_all(d, ec);
    }
  };
  static Cleanup cleanup;
  const fs::path dir = fs::temp_directory_path() / ("fineflow_db_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  cleanup.dirs.push_back(dir);
  return dir;
}

// A run of case `index`: its case.json, run.json and (with metrics > 0) metrics.json with
// `metrics` metrics (value = index + k / 7, exact doubles) and one 5-point series.
struct RunSpec {
  int index = 0;
  int metrics = 4;
  std::string status = "completed";
  std::string code_version = "v0.1-7-g0123456789ab";
  std::string start = "2026-12-13T07:00:00Z";
};

inline json case_json(int index) {
  return {{"case_type", "spreading"}, {"name", "spread " + std::to_string(index)}, {"seed", index},
          {"scale", "smoke"}, {"fine_fraction", 0.01 * index},
          {"materials", {{"steel", {{"z0", 7e-10}, {"density", 5500.0}}}}},
          {"blade", {{"speed", 0.05}, {"gap", 1.5e-4}}}, {"flags", {true, false, true}}};
}

inline std::string case_id(int index) {
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016x", 0xca5e0000 + index);
  return buffer;
}

inline json run_json(const RunSpec& s) {
  json r = {{"solver", "core"}, {"solver_version", s.code_version}, {"code_version", s.code_version},
            {"commit", "0123456789abcdef0123456789abcdef01234567"}, {"dirty", false},
            {"build_type", "Release"}, {"compiler", "GNU 12.2.0"}, {"host", "testhost"}, {"threads", 2},
            {"case_file", "cases/c.json"}, {"case_id", case_id(s.index)}, {"case_type", "spreading"},
            {"seed", s.index}, {"start", s.start}, {"status", s.status}, {"error", nullptr}};
  if (s.status != "running") {
    r["end"] = "2026-12-13T07:05:00Z";
    r["wall_seconds"] = 300.25;
  }
  if (s.status == "completed") {
    r.update({{"steps", 123456}, {"simulated_time", 0.0125}, {"compute_seconds", 299.5},
              {"particle_steps_per_second", 4.125e6}, {"particles", 8000}, {"dt", 1.0e-7},
              {"stages", {"deposited", "blade_1", "final"}}});
  }
  if (s.status == "failed") r["error"] = "stability check: particle 17 moved more than its radius in one step";
  return r;
}

inline double metric_value(int index, int k) { return index + k / 7.0; }

inline json metrics_json(const RunSpec& s) {
  json m = {{"format", "fineflow-metrics"}, {"version", 1}, {"case_id", case_id(s.index)},
            {"case_type", "spreading"}, {"solver", "core"}, {"code_version", s.code_version},
            {"metrics", json::array()}, {"series", json::array()}};
  for (int k = 0; k < s.metrics; ++k)
    m["metrics"].push_back({{"name", "metric_" + std::to_string(k)}, {"stage", k % 2 ? "final" : "deposited"},
                            {"value", metric_value(s.index, k)}, {"unit", "1"}});
  m["metrics"].push_back({{"name", "projection_index"}, {"stage", "final"}, {"value", nullptr}, {"unit", "1"},
                          {"note", "fewer than 3 fines"}});
  json series = {{"name", "req_histogram"}, {"stage", "deposited"}, {"x_unit", "m"}, {"unit", "1"},
                 {"x", json::array()}, {"value", json::array()}};
  for (int k = 0; k < 5; ++k) {
    series["x"].push_back(1e-6 * (k + 1) / 3.0);
    series["value"].push_back(k == 2 ? json(nullptr) : json(s.index * 10 + k));
  }
  m["series"].push_back(series);
  return m;
}

inline void write(const fs::path& file, const json& content) { std::ofstream(file) << content.dump(2) << '\n'; }

// Writes the folder; returns it.
inline fs::path write_run(const fs::path& dir, const RunSpec& s, bool with_metrics = true) {
  fs::create_directories(dir);
  write(dir / "run.json", run_json(s));
  write(dir / "case.json", case_json(s.index));
  if (with_metrics) write(dir / "metrics.json", metrics_json(s));
  return dir;
}

inline std::string bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Every row of every table, in a fixed order: equal dumps = equal content.
inline std::string dump(sqlite3* db) {
  std::vector<std::string> tables;
  {
    results_db::Statement s(db, "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name");
    while (s.step()) tables.push_back(s.text(0));
  }
  std::string out;
  for (const auto& t : tables) {
    out += "[" + t + "]\n";
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db, ("SELECT * FROM \"" + t + "\"").c_str(), -1, &stmt, nullptr) != SQLITE_OK)
      return "cannot read " + t;
    std::vector<std::string> rows;
    while (sqlite3_step(stmt) == SQLITE_ROW) {
      std::string row;
      for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
        char buffer[40];
        switch (sqlite3_column_type(stmt, c)) {
          case SQLITE_NULL: row += "NULL"; break;
          case SQLITE_INTEGER: row += std::to_string(sqlite3_column_int64(stmt, c)); break;
          case SQLITE_FLOAT:
            std::snprintf(buffer, sizeof buffer, "%.17g", sqlite3_column_double(stmt, c));
            row += buffer;
            break;
          default:
            row += '\'';
            row.append(reinterpret_cast<const char*>(sqlite3_column_text(stmt, c)));
            row += '\'';
        }
        row += "|";
      }
      rows.push_back(row);
    }
    sqlite3_finalize(stmt);
    std::sort(rows.begin(), rows.end());
    for (const auto& r : rows) out += r + "\n";
  }
  return out;
}

inline std::int64_t count(sqlite3* db, const std::string& table) {
  return results_db::query_integer(db, "SELECT count(*) FROM " + table);
}

}  // namespace ff::test_db
