#pragma once
// The results database (docs/formats.md, "Results database"): one SQLite file that holds code
// versions, studies, cases, runs, metrics and series. This library is its one writer; Python
// reads it (fineflow_formats/results_db.py).
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

struct sqlite3;

namespace ff::results_db {

// The ordered migrations, embedded from results_db/migrations/NNN_words.sql at build time.
// Migration i leads from version i - 1 to version i; version 0 is an empty file.
struct Migration {
  int version;
  const char* name;
  const char* sql;
};
std::span<const Migration> migrations();
inline int latest_version() { return migrations().back().version; }
const char* reference_schema();  // results_db/schema.sql, the schema the migrations end at

constexpr std::int64_t kApplicationId = 0x66666462;  // "ffdb" in the file header

// The file was refused (newer schema, not a fineflow database, corrupt): nothing was written.
class RefusedError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What one ingest did to the database.
struct IngestResult {
  enum class Outcome { added, updated, unchanged };
  Outcome outcome = Outcome::unchanged;
  bool metrics_replaced = false;  // an update replaced the run's metrics and series
  bool joined_study = false;      // the case was newly added to the --study
  std::int64_t run_id = 0;
  std::string case_id, solver, status;
  bool has_metrics = false;  // the folder has a metrics.json
  std::size_t metrics = 0, series = 0;
};
const char* to_string(IngestResult::Outcome outcome);

class Database {
 public:
  enum class Mode {
    write,      // creates the file if missing, sets WAL mode, migrates an older schema
    read_only,  // never writes (PRAGMA query_only); an older schema is reported, not migrated
  };
  // Checks the file before anything can write to it: a corrupt file, a database that is not
  // fineflow's, or a schema newer than latest_version() throws RefusedError and the file is
  // left byte for byte as it was. busy_timeout_ms: how long to wait for other writers.
  explicit Database(std::string file, Mode mode = Mode::write, int busy_timeout_ms = 60000);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  // Ingests one run folder (run.json, case.json, optional metrics.json) in one transaction:
  // on any error (a missing or malformed file names the file and the JSON path) nothing of the
  // run is written. Idempotent; a re-ingest brings the run's rows to the folder's current
  // content. study: when not empty, the run's case is made a member of this study.
  IngestResult ingest(const std::string& run_dir, const std::string& study = {});

  int schema_version() const;
  // Rows per table (the tables of the file's own schema version), in schema order.
  std::vector<std::pair<std::string, std::int64_t>> counts() const;
  const std::string& file() const { return file_; }
  sqlite3* handle() const { return db_; }

 private:
  std::string file_;
  sqlite3* db_ = nullptr;
};

// Brings a database at version < target to version target (<= latest_version()) in one
// transaction; for the migration tests and Database's own upgrade.
void migrate(sqlite3* db, int target);
int user_version(sqlite3* db);

}  // namespace ff::results_db
