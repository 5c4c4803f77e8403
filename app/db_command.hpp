#pragma once
// `fineflow db ingest|info|migrate`: the command-line face of results_db.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace ff::app {

class DbCommand {
 public:
  explicit DbCommand(CLI::App& app);  // registers `db` and its subcommands
  bool chosen() const { return db_->parsed(); }
  int run() const;  // 0: all done; 1: some run folders failed to ingest; 2: the database was refused

 private:
  CLI::App* db_;
  CLI::App* ingest_;
  CLI::App* info_;
  CLI::App* migrate_;
  std::string file_, study_;
  std::vector<std::string> run_dirs_;
};

}  // namespace ff::app
