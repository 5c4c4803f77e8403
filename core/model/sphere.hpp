#pragma once
#include <numbers>

namespace ff::model {

// The volume of a sphere of radius r. Masses, densities and solid volumes all use it.
inline double sphere_volume(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }

// The same volume from a diameter, as the size tables give it. A separate spelling (pi/6 d^3)
// because its rounding differs from sphere_volume(d / 2) in the last bit, and the sampled
// mixtures and the case geometry derived from it are pinned bit for bit.
inline double sphere_volume_of_diameter(double d) { return std::numbers::pi / 6.0 * d * d * d; }

}  // namespace ff::model
