#pragma once
#include <functional>
#include <random>
#include <vector>

#include "core/model/vec.hpp"
#include "core/world/periodic_box.hpp"

namespace ff::cases {

// Random sequential insertion without overlap in the region [lo, hi] (periodic axes of `box`
// wrap), largest spheres first, O(N) per pass with a cell grid. Each sphere lies wholly inside
// the region along non-periodic axes. Throws if a sphere finds no place in `max_attempts`
// tries (the requested solid fraction is too high for random insertion, ~0.3 at most).
// `place`, when given, may move a candidate (e.g. onto a plane) and rejects it by returning
// false (e.g. outside a cylinder); the moved candidate must stay inside [lo, hi].
using Placement = std::function<bool(Vec3& x, double r)>;
std::vector<Vec3> insert_without_overlap(const std::vector<double>& radii, const Vec3& lo,
                                         const Vec3& hi, const PeriodicBox& box,
                                         std::mt19937_64& rng, int max_attempts = 2000,
                                         const Placement& place = {});

}  // namespace ff::cases
