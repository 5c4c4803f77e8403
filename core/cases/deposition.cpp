#include "core/cases/deposition.hpp"

#include <cmath>

namespace ff::cases {

double mean_kinetic_energy(const Particles& p) {
  if (p.size() == 0) return 0.0;
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    e += 0.5 * p.mass[i] * p.v[i].squaredNorm() + 0.5 / p.inv_inertia[i] * p.w[i].squaredNorm();
  return e / double(p.size());
}

SettleResult settle(Engine& engine, double threshold, double min_time, double max_time, int check_every,
                    double progress_seconds) {
  return settle_from(engine, threshold, min_time, max_time, check_every, progress_seconds, engine.time(),
                     engine.steps(), {});
}

SettleResult settle_from(Engine& engine, double threshold, double min_time, double max_time, int check_every,
                         double progress_seconds, double start_time, std::int64_t start_step,
                         const std::function<void()>& after_step) {
  const std::int64_t budget = std::int64_t(std::ceil(max_time / engine.dt()));
  io::Progress progress("deposition", budget, engine.world().particles.size(), progress_seconds);
  // checks come before each step, so a run resumed at any step boundary checks as the original
  for (;;) {
    const std::int64_t k = engine.steps() - start_step;
    if (k > 0 && k % check_every == 0) {
      const double ke = mean_kinetic_energy(engine.world().particles);
      progress.update(k, engine.time());
      const double elapsed = engine.time() - start_time;
      if ((ke < threshold && elapsed >= min_time) || elapsed >= max_time) {
        progress.finish(k, engine.time());
        return {ke < threshold && elapsed >= min_time, ke, k};
      }
    }
    engine.step();
    if (after_step) after_step();
  }
}

}  // namespace ff::cases
