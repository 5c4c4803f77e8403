#pragma once
#include <vector>

#include "core/world/particles.hpp"

namespace ff::metrics {

// How the powder passes the blade (docs/metrics.md, "Flow at the blade"): in a window x in
// [x0, x1] across the whole periodic width, slices [k h, (k + 1) h) above the bed, each with its
// solid fraction (the spheres cut exactly by the slice's planes; overlap lenses are not
// subtracted: 4-6e-12 of the solid in the paper-scale piles) and the mean vx of its solid,
// weighted by the volume each sphere has in the slice.
struct SliceProfile {
  std::vector<double> height;          // the slices' mid-heights above the bed, m
  std::vector<double> solid_fraction;  // 1
  std::vector<double> mean_vx;         // m/s; NaN in a slice without solid
};
SliceProfile slice_profile(const Particles& p, double x0, double x1, double width, double bed_z,
                           double slice, int slices);

// The lowest height at which `value` first reaches `level` going up, interpolated linearly
// between the neighbouring mid-heights; NaN if it never does (empty slices are skipped).
double first_crossing(const std::vector<double>& height, const std::vector<double>& value, double level);

// The solid height of the slices below `top` (sum of solid fraction x slice height; a slice
// that `top` cuts counts in proportion).
double solid_height(const SliceProfile& profile, double slice, double top);

}  // namespace ff::metrics
