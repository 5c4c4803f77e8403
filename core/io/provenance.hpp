#pragma once
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include "core/io/json_reader.hpp"

namespace ff::io {

// Code version (git describe with dirty flag, captured at build time), build type, compiler,
// host and the thread count requested (threads_requested: `--threads`, 0 for the engine's pick):
// attached to every run. run.json's `threads`, the count the engine uses, is written by
// RunRecord (when requested) or by the case runner (its engine's pick).
json provenance();
std::string code_version();
std::string utc_now();  // ISO 8601

// One segment of a run: a fresh run is one, each resume adds one (run.json's `segments`).
// What a segment counts ends at the run's end or at the checkpoint the next segment resumed
// from: the steps it ran after that checkpoint were run again by the next one.
struct RunSegment {
  std::int64_t first_step = 0;   // the step it started from (its checkpoint's; 0 for a fresh run)
  std::int64_t steps = 0;        // steps it ran
  double particle_steps = 0.0;   // the particles it moved, summed over its steps
  double compute_seconds = 0.0;  // the case runner's time
  int checkpoints_written = 0;
};

// run.json of a run folder. Written at the start (status "running"), as the run goes, and at
// the end ("completed" or "failed" with the error), always atomically. The totals over the
// segments (wall_seconds, compute_seconds, checkpoints_written, particle_steps_per_second)
// are the run's, however often it was resumed.
class RunRecord {
 public:
  // `initial`: a fresh run's first data, or a resumed run's data at its checkpoint (with its
  // start and earlier segments). Written at once unless `write_now` is false.
  RunRecord(std::string run_dir, json initial, bool write_now = true);
  json& data() { return data_; }
  const json& data() const { return data_; }
  // Throws std::runtime_error when the file cannot be written (the last good run.json stays).
  void write() const;
  // run.json's data with `segment` (this one, so far) appended to `segments` and the totals
  // over all segments: what a checkpoint keeps, and what complete() writes.
  json with_segment(const RunSegment& segment) const;
  // The final status. Never throws: a failed write is reported on stderr and leaves the last
  // good run.json; returns whether the record was written.
  bool complete(const RunSegment& segment) noexcept;
  bool fail(const std::string& error) noexcept;
  double elapsed() const;  // wall seconds of this segment

 private:
  bool write_final() noexcept;
  std::string file_;
  json data_;
  std::string segment_start_;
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
