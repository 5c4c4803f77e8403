#include "results_db/results_db.hpp"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "results_db/sqlite.hpp"

namespace ff::results_db {

namespace {

const char* kUntouched = "; the file was left untouched";

// What the file holds before anything writes to it.
struct FileState {
  int version = 0;
  std::int64_t application_id = 0;
  std::int64_t objects = 0;  // entries of sqlite_master
};

// In one read transaction: another process creating the schema meanwhile must not be seen
// half (tables already there, version not yet).
FileState read_state(sqlite3* db, bool integrity_check) {
  FileState s;
  exec(db, "BEGIN");
  try {
    s.version = user_version(db);
    s.application_id = query_integer(db, "PRAGMA application_id");
    s.objects = query_integer(db, "SELECT count(*) FROM sqlite_master");
    // A damaged page deep in the file passes the header reads; the check reads every page.
    if (integrity_check) {
      Statement check(db, "PRAGMA quick_check");
      if (!check.step() || check.text(0) != "ok") throw SqlError(SQLITE_CORRUPT, "integrity check: " + check.text(0));
    }
    exec(db, "COMMIT");
  } catch (...) {
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  return s;
}

// Refuses what this code must not write to; reads only.
void check_state(const std::string& file, const FileState& s) {
  if (s.version > latest_version())
    throw RefusedError(file + ": schema version " + std::to_string(s.version) +
                       " is newer than this fineflow knows (" + std::to_string(latest_version()) +
                       "): use a newer fineflow" + kUntouched);
  if (s.version == 0 && s.objects > 0)
    throw RefusedError(file + ": not a fineflow results database (it holds tables but no schema version)" +
                       kUntouched);
  if (s.version > 0 && s.application_id != kApplicationId)
    throw RefusedError(file + ": not a fineflow results database (application_id " +
                       std::to_string(s.application_id) + ", expected " + std::to_string(kApplicationId) +
                       ")" + kUntouched);
}

// journal_mode cannot wait through the busy handler when another connection is converting the
// same fresh file at the same moment, so it is retried here until the timeout.
void set_wal(sqlite3* db, int busy_timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(busy_timeout_ms);
  for (;;) {
    try {
      Statement s(db, "PRAGMA journal_mode = WAL");
      if (s.step() && s.text(0) == "wal") return;
      throw SqlError(SQLITE_ERROR, "the journal mode stayed \"" + s.text(0) + "\"");
    } catch (const SqlError& e) {
      if ((e.code() != SQLITE_BUSY && e.code() != SQLITE_LOCKED) || std::chrono::steady_clock::now() > deadline)
        throw;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
}

}  // namespace

int user_version(sqlite3* db) { return static_cast<int>(query_integer(db, "PRAGMA user_version")); }

void migrate(sqlite3* db, int target) {
  if (target < 0 || target > latest_version())
    throw std::invalid_argument("migrate: no schema version " + std::to_string(target));
  exec(db, "BEGIN IMMEDIATE");
  try {
    // Read again under the write lock: another process may have migrated meanwhile.
    const int from = user_version(db);
    if (from > target) throw std::invalid_argument("migrate: the database is already at version " + std::to_string(from));
    for (const Migration& m : migrations()) {
      if (m.version <= from || m.version > target) continue;
      try {
        exec(db, m.sql);
      } catch (const SqlError& e) {
        throw SqlError(e.code(), std::string("migration ") + m.name + ": " + e.what());
      }
    }
    if (from < target) exec(db, "PRAGMA user_version = " + std::to_string(target));
    exec(db, "COMMIT");
  } catch (...) {
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

const char* to_string(IngestResult::Outcome outcome) {
  switch (outcome) {
    case IngestResult::Outcome::added: return "added";
    case IngestResult::Outcome::updated: return "updated";
    case IngestResult::Outcome::unchanged: return "unchanged";
  }
  return "?";
}

Database::Database(std::string file, Mode mode, int busy_timeout_ms) : file_(std::move(file)) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool exists = fs::exists(file_, ec);
  if (exists && !fs::is_regular_file(file_, ec)) throw RefusedError(file_ + ": not a regular file");
  if (!exists && mode == Mode::read_only) throw RefusedError(file_ + ": no such database");
  // Read-only use still opens a writable file read-write, with writes refused by query_only:
  // only such a connection removes the -wal and -shm files of a WAL database when it closes.
  const bool writable = exists && access(file_.c_str(), W_OK) == 0;
  const int flags = mode == Mode::write ? SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE
                                        : writable ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY;
  const int rc = sqlite3_open_v2(file_.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw RefusedError(file_ + ": cannot open: " + message);
  }
  try {
    sqlite3_extended_result_codes(db_, 0);
    sqlite3_busy_timeout(db_, busy_timeout_ms);
    if (mode == Mode::read_only) exec(db_, "PRAGMA query_only = ON");
    FileState state;
    try {
      state = read_state(db_, exists && fs::file_size(file_, ec) > 0);
    } catch (const SqlError& e) {
      throw RefusedError(file_ + ": not a readable SQLite database or corrupt (" + e.what() + ")" + kUntouched);
    }
    check_state(file_, state);
    if (mode == Mode::write) {
      set_wal(db_, busy_timeout_ms);
      exec(db_, "PRAGMA synchronous = NORMAL");  // durable enough in WAL mode, and faster
      exec(db_, "PRAGMA foreign_keys = ON");
      if (state.version < latest_version()) {
        migrate(db_, latest_version());
        check_state(file_, read_state(db_, false));
      }
    }
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Database::~Database() { sqlite3_close(db_); }

int Database::schema_version() const { return user_version(db_); }

std::vector<std::pair<std::string, std::int64_t>> Database::counts() const {
  std::vector<std::string> tables;
  {
    Statement s(db_, "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY rowid");
    while (s.step()) tables.push_back(s.text(0));
  }
  std::vector<std::pair<std::string, std::int64_t>> out;
  for (const auto& t : tables) out.emplace_back(t, query_integer(db_, "SELECT count(*) FROM \"" + t + "\""));
  return out;
}

}  // namespace ff::results_db
