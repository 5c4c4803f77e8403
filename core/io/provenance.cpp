#include "core/io/provenance.hpp"

#include "core/threads/team.hpp"
#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <fstream>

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
          {"threads", threads_set() > 0 ? threads_set() : threads_available()}};
}

RunRecord::RunRecord(std::string run_dir, json initial)
    : file_(std::move(run_dir) + "/run.json"), data_(std::move(initial)) {
  data_.update(provenance());
  data_["solver"] = "core";
  data_["solver_version"] = FINEFLOW_GIT_DESCRIBE;
  data_["start"] = utc_now();
  data_["status"] = "running";
  data_["error"] = nullptr;
  write();
}

void RunRecord::write() const {
  const std::string partial = file_ + ".partial";
  {
    std::ofstream out(partial);
    if (!out) throw std::runtime_error("cannot write " + partial);
    out << data_.dump(2) << '\n';
  }
  std::rename(partial.c_str(), file_.c_str());
}

void RunRecord::fail(const std::string& error) {
  data_["status"] = "failed";
  data_["error"] = error;
  data_["end"] = utc_now();
  data_["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  write();
}

void RunRecord::complete() {
  data_["status"] = "completed";
  data_["end"] = utc_now();
  data_["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  write();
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
