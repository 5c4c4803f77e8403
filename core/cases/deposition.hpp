#pragma once
#include <functional>
#include <cstdint>

#include "core/engine/engine.hpp"
#include "core/io/provenance.hpp"

namespace ff::cases {

struct SettleResult {
  bool settled;                   // false: stopped at max_time
  double mean_kinetic_energy;     // per particle, J, at the end
  std::int64_t steps;
};

// Runs the engine until the mean kinetic energy per particle (translational + rotational) is
// below `threshold` J, checked every `check_every` steps once `min_time` has passed (so a pile
// released at rest is not taken as settled), or until `max_time` of simulated time has passed.
// Shows progress.
SettleResult settle(Engine& engine, double threshold, double min_time, double max_time,
                    int check_every = 200, double progress_seconds = 2.0);

// The same, resumable: time and the check cadence count from (start_time, start_step), and
// `after_step` runs after every step (checkpoints).
SettleResult settle_from(Engine& engine, double threshold, double min_time, double max_time, int check_every,
                         double progress_seconds, double start_time, std::int64_t start_step,
                         const std::function<void()>& after_step);

double mean_kinetic_energy(const Particles& p);

}  // namespace ff::cases
