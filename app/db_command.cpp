#include "app/db_command.hpp"

#include <cstdio>
#include <exception>

#include "results_db/results_db.hpp"

namespace ff::app {

DbCommand::DbCommand(CLI::App& app) {
  db_ = app.add_subcommand("db", "the results database (SQLite): ingest run folders, show its content");
  db_->require_subcommand(1);
  ingest_ = db_->add_subcommand("ingest", "ingest run folders (run.json, case.json, metrics.json), one transaction each");
  ingest_->add_option("run_dirs", run_dirs_, "run folders")->required();
  ingest_->add_option("--study", study_, "make the runs' cases members of this study");
  info_ = db_->add_subcommand("info", "schema version and row counts");
  migrate_ = db_->add_subcommand("migrate", "bring an older database to this fineflow's schema version");
  for (auto* sub : {ingest_, info_, migrate_}) sub->add_option("--db", file_, "database file")->required();
}

int DbCommand::run() const {
  using results_db::Database;
  try {
    if (*info_) {
      const Database db(file_, Database::Mode::read_only);
      const int version = db.schema_version();
      std::printf("%s: schema version %d (this fineflow: %d%s)\n", file_.c_str(), version, results_db::latest_version(),
                  version < results_db::latest_version() ? "; `fineflow db migrate` upgrades it" : "");
      for (const auto& [table, rows] : db.counts()) std::printf("  %-16s %lld\n", table.c_str(), static_cast<long long>(rows));
      return 0;
    }
    Database db(file_, Database::Mode::write);
    if (*migrate_) {
      std::printf("%s: schema version %d\n", file_.c_str(), db.schema_version());
      return 0;
    }
    int failed = 0;
    for (const std::string& dir : run_dirs_) {
      try {
        const results_db::IngestResult r = db.ingest(dir, study_);
        std::printf("fineflow db ingest: %s: %s run %lld (case %s, %s, %s; %zu metrics, %zu series%s%s%s)\n",
                    dir.c_str(), results_db::to_string(r.outcome), static_cast<long long>(r.run_id), r.case_id.c_str(),
                    r.solver.c_str(), r.status.c_str(), r.metrics, r.series, r.has_metrics ? "" : ", no metrics.json",
                    r.metrics_replaced ? ", metrics replaced" : "", r.joined_study ? ", joined the study" : "");
      } catch (const std::exception& e) {
        ++failed;
        std::fprintf(stderr, "fineflow db ingest: %s: not ingested: %s\n", dir.c_str(), e.what());
      }
    }
    if (failed) {
      std::fprintf(stderr, "fineflow db ingest: %d of %zu run folders failed; the others were ingested\n", failed,
                   run_dirs_.size());
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fineflow db: error: %s\n", e.what());
    return 2;
  }
}

}  // namespace ff::app
