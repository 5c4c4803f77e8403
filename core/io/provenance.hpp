#pragma once
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include "core/io/json_reader.hpp"

namespace ff::io {

// Code version (git describe with dirty flag, captured at build time), build type, compiler,
// host and threads: attached to every run.
json provenance();
std::string code_version();
std::string utc_now();  // ISO 8601

// run.json of a run folder. Written at the start (status "running") and at the end
// ("completed" or "failed" with the error), always atomically.
class RunRecord {
 public:
  RunRecord(std::string run_dir, json initial);
  json& data() { return data_; }
  void write() const;
  void fail(const std::string& error);
  void complete();

 private:
  std::string file_;
  json data_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// Progress lines for long phases: step, simulated time, % done, ETA, throughput (over the
// interval since the previous line, so the ETA follows a run that slows down as it compacts).
class Progress {
 public:
  Progress(std::string phase, std::int64_t total_steps, std::size_t particles, double interval_seconds,
           std::FILE* stream = stderr);
  void update(std::int64_t step, double sim_time);
  void finish(std::int64_t step, double sim_time);
  double elapsed() const;

 private:
  void print(std::int64_t step, double sim_time, bool final);
  std::string phase_;
  std::int64_t total_;
  std::size_t particles_;
  double interval_;
  std::FILE* stream_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_ = start_;
  std::int64_t first_step_ = -1;
  std::int64_t last_step_ = 0;  // step at the previous line: the rate shown is the recent one
};

}  // namespace ff::io
