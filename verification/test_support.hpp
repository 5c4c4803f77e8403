#pragma once
// Constants and small formulas the suites share.
#include <numbers>

#include "core/model/sphere.hpp"

namespace ff::test_support {

constexpr double kPi = std::numbers::pi;
inline double sphere_mass(double r, double density) { return model::sphere_volume(r) * density; }

}  // namespace ff::test_support
