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
  const double t0 = engine.time();
  const std::int64_t s0 = engine.steps();
  const std::int64_t budget = std::int64_t(std::ceil(max_time / engine.dt()));
  io::Progress progress("deposition", budget, engine.world().particles.size(), progress_seconds);
  double ke = mean_kinetic_energy(engine.world().particles);
  while (engine.time() - t0 < max_time) {
    for (int k = 0; k < check_every; ++k) engine.step();
    ke = mean_kinetic_energy(engine.world().particles);
    progress.update(engine.steps() - s0, engine.time());
    if (ke < threshold && engine.time() - t0 >= min_time) {
      progress.finish(engine.steps() - s0, engine.time());
      return {true, ke, engine.steps() - s0};
    }
  }
  progress.finish(engine.steps() - s0, engine.time());
  return {false, ke, engine.steps() - s0};
}

}  // namespace ff::cases
