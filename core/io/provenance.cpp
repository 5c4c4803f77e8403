#include "core/io/provenance.hpp"

#include "core/threads/team.hpp"
#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <fstream>

#include "core/io/file_write.hpp"
#include "fineflow_version.hpp"

namespace ff::io {

std::string code_version() { return FINEFLOW_GIT_DESCRIBE; }

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buffer;
}

json provenance() {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  return {{"code_version", FINEFLOW_GIT_DESCRIBE},
          {"commit", FINEFLOW_GIT_COMMIT},
          {"dirty", FINEFLOW_GIT_DIRTY},
          {"build_type", FINEFLOW_BUILD_TYPE},
          {"compiler", FINEFLOW_COMPILER},
          {"host", host},
          {"threads_requested", threads_set()}};
}

RunRecord::RunRecord(std::string run_dir, json initial, bool write_now)
    : file_(std::move(run_dir) + "/run.json"), data_(std::move(initial)), segment_start_(utc_now()) {
  data_.update(provenance());
  // `threads` is the count the engine uses: the one requested, else the runner writes the
  // engine's pick once it has made its engine (a resumed run's earlier count is not this one's)
  data_.erase("threads");
  if (threads_set() > 0) data_["threads"] = threads_set();
  data_["solver"] = "core";
  data_["solver_version"] = FINEFLOW_GIT_DESCRIBE;
  if (!data_.contains("start")) data_["start"] = segment_start_;  // a resumed run keeps its own
  data_["status"] = "running";
  data_["error"] = nullptr;
  if (write_now) write();
}

double RunRecord::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void RunRecord::write() const {
  // a message may quote bytes of a file that is not UTF-8: written replaced, never refused
  write_atomically(file_, data_.dump(2, ' ', false, json::error_handler_t::replace) + "\n", "run.json");
}

json RunRecord::with_segment(const RunSegment& s) const {
  json out = data_;
  json& segments = out["segments"];
  if (!segments.is_array()) segments = json::array();
  segments.push_back({{"start", segment_start_}, {"end", utc_now()}, {"host", data_.value("host", "")},
                      {"threads", data_.value("threads", 0)}, {"first_step", s.first_step}, {"steps", s.steps},
                      {"particle_steps", s.particle_steps}, {"compute_seconds", s.compute_seconds},
                      {"wall_seconds", elapsed()}, {"checkpoints_written", s.checkpoints_written}});
  double wall = 0.0, compute = 0.0, particle_steps = 0.0;
  std::int64_t checkpoints = 0;
  for (const json& e : segments) {
    wall += e.value("wall_seconds", 0.0);
    compute += e.value("compute_seconds", 0.0);
    particle_steps += e.value("particle_steps", 0.0);
    checkpoints += e.value("checkpoints_written", std::int64_t(0));
  }
  out["wall_seconds"] = wall;
  out["compute_seconds"] = compute;
  out["checkpoints_written"] = checkpoints;
  out["particle_steps_per_second"] = compute > 0.0 ? particle_steps / compute : 0.0;
  return out;
}

bool RunRecord::write_final() noexcept {
  try {
    write();
    return true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fineflow: error: the run's final status (%s) is not recorded: %s; %s keeps its last good state\n",
                 data_.value("status", "?").c_str(), e.what(), file_.c_str());
  } catch (...) {
    std::fprintf(stderr, "fineflow: error: the run's final status is not recorded in %s\n", file_.c_str());
  }
  return false;
}

bool RunRecord::complete(const RunSegment& segment) noexcept {
  try {
    data_ = with_segment(segment);
    data_["status"] = "completed";
    data_["end"] = utc_now();
  } catch (...) {
    return fail("the run completed but its record could not be made");
  }
  return write_final();
}

bool RunRecord::fail(const std::string& error) noexcept {
  try {
    data_["status"] = "failed";
    data_["error"] = error;
    data_["end"] = utc_now();
    // the earlier segments' wall time and this one's (a failed segment adds no steps to the run)
    double wall = elapsed();
    if (data_.contains("segments") && data_["segments"].is_array())
      for (const json& e : data_["segments"]) wall += e.value("wall_seconds", 0.0);
    data_["wall_seconds"] = wall;
  } catch (...) {
  }
  return write_final();
}

Progress::Progress(std::string phase, std::int64_t total_steps, std::size_t particles,
                   double interval_seconds, std::FILE* stream)
    : phase_(std::move(phase)), total_(total_steps), particles_(particles),
      interval_(interval_seconds), stream_(stream) {}

double Progress::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::update(std::int64_t step, double sim_time) {
  if (first_step_ < 0) last_step_ = first_step_ = step;
  if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last_).count() < interval_) return;
  print(step, sim_time, false);
}

void Progress::finish(std::int64_t step, double sim_time) { print(step, sim_time, true); }

void Progress::print(std::int64_t step, double sim_time, bool final) {
  const auto now = std::chrono::steady_clock::now();
  if (first_step_ < 0) last_step_ = first_step_ = 0;
  const double since_last = std::chrono::duration<double>(now - last_).count();
  const double seconds = elapsed();
  const double rate = final ? (seconds > 0.0 ? double(step - first_step_) / seconds : 0.0)
                            : (since_last > 0.0 ? double(step - last_step_) / since_last : 0.0);
  last_ = now;
  last_step_ = step;
  if (!stream_) return;
  const double percent = total_ > 0 ? 100.0 * double(step) / double(total_) : 100.0;
  const double eta = rate > 0.0 && total_ > step ? double(total_ - step) / rate : 0.0;
  std::fprintf(stream_, "[%s] step %lld/%lld (%.1f%%) t=%.4g s  %s %.0f s  %.3g particle-steps/s\n",
               phase_.c_str(), static_cast<long long>(step), static_cast<long long>(total_), percent,
               sim_time, final ? "took" : "ETA", final ? seconds : eta, rate * double(particles_));
  std::fflush(stream_);
}

}  // namespace ff::io
